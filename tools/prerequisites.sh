# Sourced by tools/demo.sh and tools/test.sh: check the system packages the build and the
# tests need, and when one is missing say in one line which package and how to install it
# on this machine (as root, or with sudo where there is one), then stop.

# The apt-get command line for packages "$@", as this machine runs it.
install_line() {
  if [ "$(id -u)" -eq 0 ]; then
    echo "apt-get install -y $*"
  elif command -v sudo >/dev/null 2>&1; then
    echo "sudo apt-get install -y $*"
  else
    echo "apt-get install -y $* (as root)"
  fi
}

# libclang for bindgen (the FMI headers of fmi-sys), where clang-sys looks for it.
have_libclang() {
  if [ -n "${LIBCLANG_PATH:-}" ] && ls "$LIBCLANG_PATH"/libclang*.so* >/dev/null 2>&1; then
    return 0
  fi
  ldconfig -p 2>/dev/null | grep -q 'libclang[-.0-9]*\.so' && return 0
  ls /usr/lib/llvm-*/lib/libclang*.so* /usr/lib/*/libclang*.so* >/dev/null 2>&1
}

require_build_packages() {
  if ! have_libclang; then
    echo "libclang is missing (bindgen needs it for the FMI headers): $(install_line libclang-dev)" >&2
    exit 1
  fi
}

require_test_packages() {
  require_build_packages
  if ! python3 -c 'import venv, ensurepip' >/dev/null 2>&1; then
    echo "Python's venv is missing (the fmpy tests run in one): $(install_line python3-venv)" >&2
    exit 1
  fi
}
