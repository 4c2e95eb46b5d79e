//! Cost of the FMI boundary: the paper's 10 s sinusoid under NRC (1 ms communication step,
//! 0.1 ms RK4 steps) driven through the C interface of the built `ScaraPlant` and
//! `ScaraController` shared libraries (loaded with libloading), next to the in-process
//! `scara_models::simulate` of the same work.
//!
//! Needs the release libraries: `cargo build --release --workspace`, then
//! `cargo bench -p scara-fmu --bench fmi_boundary`. `SCARA_FMU_LIB_DIR` overrides where
//! the `lib<id>.so` files are looked for (default: the target directory of the bench).
#![allow(unsafe_code, missing_docs)]

use std::ffi::CString;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use criterion::{criterion_group, Criterion};
use nalgebra::Vector2;
use scara_fmu::models::{ControllerFmu, PlantFmu};
use scara_fmu::sys::*;
use scara_fmu::FmuModel;
use scara_models::{
    simulate, state, ControlLaw, ControlLawKind, NominalModel, Plant, Reference, Sinusoid,
    StepSettings,
};

const STEP: f64 = 1e-3;
const STEPS: usize = 10_000;

fn lib_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("SCARA_FMU_LIB_DIR") {
        return dir.into();
    }
    // target/<profile>/deps/fmi_boundary-<hash> -> target/<profile>
    let exe = std::env::current_exe().expect("bench executable path");
    exe.parent()
        .and_then(|p| p.parent())
        .expect("target dir")
        .to_path_buf()
}

/// The functions of one loaded FMU binary, resolved once.
struct Library {
    _lib: libloading::Library,
    instantiate: unsafe extern "C" fn(
        fmi2String,
        fmi2Type,
        fmi2String,
        fmi2String,
        *const fmi2CallbackFunctions,
        fmi2Boolean,
        fmi2Boolean,
    ) -> fmi2Component,
    free: unsafe extern "C" fn(fmi2Component),
    setup:
        unsafe extern "C" fn(fmi2Component, fmi2Boolean, f64, f64, fmi2Boolean, f64) -> fmi2Status,
    enter: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    exit: unsafe extern "C" fn(fmi2Component) -> fmi2Status,
    set_real: unsafe extern "C" fn(fmi2Component, *const u32, usize, *const f64) -> fmi2Status,
    get_real: unsafe extern "C" fn(fmi2Component, *const u32, usize, *mut f64) -> fmi2Status,
    do_step: unsafe extern "C" fn(fmi2Component, f64, f64, fmi2Boolean) -> fmi2Status,
}

macro_rules! symbol {
    ($lib:expr, $ty:ty, $name:literal) => {{
        let f: libloading::Symbol<$ty> =
            unsafe { $lib.get($name) }.unwrap_or_else(|e| panic!("{e}"));
        (*f).expect("non-null function")
    }};
}

impl Library {
    fn load(id: &str) -> Self {
        let path =
            scara_fmu::package::find_library(&lib_dir(), id).unwrap_or_else(|e| panic!("{e}"));
        let lib = unsafe { libloading::Library::new(&path) }.expect("load FMU binary");
        Self {
            instantiate: symbol!(lib, fmi2InstantiateTYPE, b"fmi2Instantiate\0"),
            free: symbol!(lib, fmi2FreeInstanceTYPE, b"fmi2FreeInstance\0"),
            setup: symbol!(lib, fmi2SetupExperimentTYPE, b"fmi2SetupExperiment\0"),
            enter: symbol!(
                lib,
                fmi2EnterInitializationModeTYPE,
                b"fmi2EnterInitializationMode\0"
            ),
            exit: symbol!(
                lib,
                fmi2ExitInitializationModeTYPE,
                b"fmi2ExitInitializationMode\0"
            ),
            set_real: symbol!(lib, fmi2SetRealTYPE, b"fmi2SetReal\0"),
            get_real: symbol!(lib, fmi2GetRealTYPE, b"fmi2GetReal\0"),
            do_step: symbol!(lib, fmi2DoStepTYPE, b"fmi2DoStep\0"),
            _lib: lib,
        }
    }

    fn start(&self, name: &str, guid: &str) -> fmi2Component {
        let (name, guid) = (CString::new(name).unwrap(), CString::new(guid).unwrap());
        let c = unsafe {
            (self.instantiate)(
                name.as_ptr(),
                fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                std::ptr::null(),
                std::ptr::null(),
                0,
                0,
            )
        };
        assert!(!c.is_null(), "fmi2Instantiate failed");
        c
    }

    fn ok(status: fmi2Status) {
        assert_eq!(status, fmi2Status_fmi2OK);
    }
}

fn vr<M: FmuModel>(name: &str) -> u32 {
    M::variables()
        .iter()
        .position(|v| v.name == name)
        .expect(name) as u32
}

fn x0() -> [f64; 4] {
    let r0 = Sinusoid::default().sample(0.0);
    [r0.q[0] + 0.1, r0.q[1] + 0.1, r0.dq[0], r0.dq[1]]
}

fn in_process() -> f64 {
    let [q1, q2, dq1, dq2] = x0();
    let mut law = ControlLaw::paper(ControlLawKind::Nrc, NominalModel::default());
    let run = simulate(
        &Plant::default(),
        &mut law,
        &Sinusoid::default(),
        StepSettings::default(),
        state(Vector2::new(q1, q2), Vector2::new(dq1, dq2)),
        STEP * STEPS as f64,
    )
    .expect("simulate");
    run.samples.last().unwrap().x[0]
}

/// The same loop through the C interface: the reference is evaluated in Rust, as
/// `simulate` does; plant and controller are FMUs.
fn through_fmi(plant: &Library, controller: &Library) -> f64 {
    let pc = plant.start("plant", &scara_fmu::description::guid(&PlantFmu::default()));
    let cc = controller.start(
        "controller",
        &scara_fmu::description::guid(&ControllerFmu::default()),
    );
    let starts: Vec<u32> = ["q1_start", "q2_start", "dq1_start", "dq2_start"]
        .map(vr::<PlantFmu>)
        .to_vec();
    let outputs: Vec<u32> = ["q1", "q2", "dq1", "dq2"].map(vr::<PlantFmu>).to_vec();
    let tau_in: Vec<u32> = ["tau1", "tau2"].map(vr::<PlantFmu>).to_vec();
    let tau_out: Vec<u32> = ["tau1", "tau2"].map(vr::<ControllerFmu>).to_vec();
    let inputs: Vec<u32> = [
        "q1", "q2", "dq1", "dq2", "qd1", "qd2", "dqd1", "dqd2", "ddqd1", "ddqd2",
    ]
    .map(vr::<ControllerFmu>)
    .to_vec();
    let reference = Sinusoid::default();
    let mut y = [0.0; 4];
    unsafe {
        for (lib, c) in [(plant, pc), (controller, cc)] {
            Library::ok((lib.setup)(c, 0, 0.0, 0.0, 0, 0.0));
            Library::ok((lib.enter)(c));
        }
        Library::ok((plant.set_real)(pc, starts.as_ptr(), 4, x0().as_ptr()));
        for (lib, c) in [(plant, pc), (controller, cc)] {
            Library::ok((lib.exit)(c));
        }
        let mut u = [0.0; 10];
        let mut tau = [0.0; 2];
        for k in 0..STEPS {
            let t = k as f64 * STEP;
            Library::ok((plant.get_real)(pc, outputs.as_ptr(), 4, y.as_mut_ptr()));
            let r = reference.sample(t);
            u[..4].copy_from_slice(&y);
            u[4..].copy_from_slice(&[r.q[0], r.q[1], r.dq[0], r.dq[1], r.ddq[0], r.ddq[1]]);
            Library::ok((controller.set_real)(cc, inputs.as_ptr(), 10, u.as_ptr()));
            Library::ok((controller.get_real)(
                cc,
                tau_out.as_ptr(),
                2,
                tau.as_mut_ptr(),
            ));
            Library::ok((plant.set_real)(pc, tau_in.as_ptr(), 2, tau.as_ptr()));
            Library::ok((plant.do_step)(pc, t, STEP, 0));
            Library::ok((controller.do_step)(cc, t, STEP, 0));
        }
        Library::ok((plant.get_real)(pc, outputs.as_ptr(), 4, y.as_mut_ptr()));
        (plant.free)(pc);
        (controller.free)(cc);
    }
    y[0]
}

fn bench(c: &mut Criterion) {
    let plant = Library::load("ScaraPlant");
    let controller = Library::load("ScaraController");
    // Same work, same answer.
    let (a, b) = (in_process(), through_fmi(&plant, &controller));
    assert!((a - b).abs() < 1e-9, "in-process q1 {a} vs FMI {b}");
    let mut group = c.benchmark_group("sinusoid_10s_nrc");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(8));
    group.bench_function("in_process_simulate", |bch| {
        bch.iter(|| black_box(in_process()))
    });
    group.bench_function("fmi_c_interface", |bch| {
        bch.iter(|| black_box(through_fmi(&plant, &controller)))
    });
    group.finish();
}

/// Best of `n` runs (s).
fn best_of(n: usize, mut f: impl FnMut() -> f64) -> f64 {
    (0..n)
        .map(|_| {
            let start = Instant::now();
            black_box(f());
            start.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn summary() {
    let plant = Library::load("ScaraPlant");
    let controller = Library::load("ScaraController");
    let inside = best_of(15, in_process);
    let through = best_of(15, || through_fmi(&plant, &controller));
    println!(
        "10 s sinusoid, {STEPS} communication steps: in-process {:.2} ms ({:.2} us/step), \
         FMI C interface {:.2} ms ({:.2} us/step), ratio {:.3} (boundary adds {:+.1} %)",
        inside * 1e3,
        inside / STEPS as f64 * 1e6,
        through * 1e3,
        through / STEPS as f64 * 1e6,
        through / inside,
        (through / inside - 1.0) * 100.0
    );
}

criterion_group!(benches, bench);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    summary();
}
