//! Test harness shared by the three FMU crates' in-process boundary tests (included with
//! `#[path]`): a safe wrapper over the exported `fmi2*` functions of the crate under test,
//! the table of functions being `scara_fmu::import::Fmi2Functions`, as for the importer,
//! and a logger that records what the FMU sends to the importer's callback.
//!
//! The logger callback is fmi-sys's C `callback_logger_handler` (a real variadic C
//! function, as the standard's type requires), which formats the message and hands it to
//! the `log` crate; [`Recorder`] collects those records per instance name.
#![allow(dead_code, unsafe_code)]

use std::ffi::CString;
use std::sync::{Mutex, Once};

use fmi_sys::fmi2::*;

/// The exported functions of the crate under test: the importer's table of FMI functions.
pub use scara_fmu::import::Fmi2Functions as Api;

/// The [`Api`] of the crate `$krate`.
#[macro_export]
macro_rules! api {
    ($krate:ident) => {
        scara_fmu::fmi2_functions!($krate)
    };
}

/// `(instance name, level, message)` of every logged record.
static RECORDS: Mutex<Vec<(String, log::Level, String)>> = Mutex::new(Vec::new());

struct Recorder;

impl log::Log for Recorder {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        RECORDS.lock().unwrap().push((
            record.target().to_owned(),
            record.level(),
            record.args().to_string(),
        ));
    }
    fn flush(&self) {}
}

static INSTALL: Once = Once::new();

fn install_logger() {
    INSTALL.call_once(|| {
        log::set_logger(&Recorder).expect("one logger");
        log::set_max_level(log::LevelFilter::Trace);
    });
}

/// Messages logged so far for instance `name`.
pub fn messages(name: &str) -> Vec<(log::Level, String)> {
    RECORDS
        .lock()
        .unwrap()
        .iter()
        .filter(|(n, _, _)| n == name)
        .map(|(_, l, m)| (*l, m.clone()))
        .collect()
}

/// Callbacks whose logger is the recording one.
pub fn callbacks() -> fmi2CallbackFunctions {
    install_logger();
    fmi2CallbackFunctions {
        logger: Some(fmi_sys::fmi2::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

pub const OK: fmi2Status = fmi2Status_fmi2OK;
pub const ERROR: fmi2Status = fmi2Status_fmi2Error;
pub const DISCARD: fmi2Status = fmi2Status_fmi2Discard;

/// One instance, freed on drop.
pub struct Fmu {
    pub api: Api,
    pub c: fmi2Component,
    pub name: String,
    _callbacks: Box<fmi2CallbackFunctions>,
}

/// Instantiate; `None` when `fmi2Instantiate` returns NULL.
pub fn instantiate(api: Api, name: &str, guid: &str, kind: fmi2Type) -> Option<Fmu> {
    instantiate_with_resources(api, name, guid, kind, None)
}

/// [`instantiate`] with an `fmuResourceLocation` URI.
pub fn instantiate_with_resources(
    api: Api,
    name: &str,
    guid: &str,
    kind: fmi2Type,
    resources: Option<&str>,
) -> Option<Fmu> {
    let callbacks = Box::new(callbacks());
    let (cname, cguid) = (CString::new(name).unwrap(), CString::new(guid).unwrap());
    let uri = resources.map(|r| CString::new(r).unwrap());
    // SAFETY: the strings and the callbacks outlive the call (the callbacks box is kept in
    // the `Fmu`); a NULL resource location is allowed.
    let c = unsafe {
        (api.instantiate)(
            cname.as_ptr(),
            kind,
            cguid.as_ptr(),
            uri.as_ref().map_or(std::ptr::null(), |u| u.as_ptr()),
            &*callbacks,
            0,
            0,
        )
    };
    (!c.is_null()).then(|| Fmu {
        api,
        c,
        name: name.to_owned(),
        _callbacks: callbacks,
    })
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: `self.c` is a live instance, freed once, here.
        unsafe { (self.api.free)(self.c) }
    }
}

impl Fmu {
    pub fn new(api: Api, name: &str, guid: &str) -> Fmu {
        instantiate(api, name, guid, fmi2Type_fmi2CoSimulation).expect("fmi2Instantiate")
    }

    pub fn setup(&self, start: f64, stop: Option<f64>) -> fmi2Status {
        // SAFETY: `self.c` is a live instance of the crate under test (freed only on drop);
        // every other pointer is to a local that outlives the call.
        unsafe {
            (self.api.setup)(
                self.c,
                0,
                0.0,
                start,
                stop.is_some() as i32,
                stop.unwrap_or(0.0),
            )
        }
    }
    pub fn enter(&self) -> fmi2Status {
        // SAFETY: `self.c` is a live instance of the crate under test (freed only on drop);
        // every other pointer is to a local that outlives the call.
        unsafe { (self.api.enter)(self.c) }
    }
    pub fn exit(&self) -> fmi2Status {
        // SAFETY: `self.c` is a live instance of the crate under test (freed only on drop);
        // every other pointer is to a local that outlives the call.
        unsafe { (self.api.exit)(self.c) }
    }
    pub fn terminate(&self) -> fmi2Status {
        // SAFETY: `self.c` is a live instance of the crate under test (freed only on drop);
        // every other pointer is to a local that outlives the call.
        unsafe { (self.api.terminate)(self.c) }
    }
    pub fn reset(&self) -> fmi2Status {
        // SAFETY: `self.c` is a live instance of the crate under test (freed only on drop);
        // every other pointer is to a local that outlives the call.
        unsafe { (self.api.reset)(self.c) }
    }
    /// setupExperiment, enter and exit initialization with `reals` set in between.
    pub fn initialize(&self, reals: &[(u32, f64)]) {
        assert_eq!(self.setup(0.0, None), OK);
        assert_eq!(self.enter(), OK);
        for &(vr, v) in reals {
            assert_eq!(self.set_real(&[vr], &[v]), OK);
        }
        assert_eq!(self.exit(), OK);
    }
    pub fn get_real(&self, vrs: &[u32]) -> Result<Vec<f64>, fmi2Status> {
        let mut out = vec![0.0; vrs.len()];
        // SAFETY: `self.c` is a live instance of the crate under test (freed only on drop);
        // both arrays hold `vrs.len()` elements.
        let s = unsafe { (self.api.get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        if s == OK {
            Ok(out)
        } else {
            Err(s)
        }
    }
    pub fn set_real(&self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: `self.c` is a live instance of the crate under test (freed only on drop);
        // both arrays hold `vrs.len()` elements.
        unsafe { (self.api.set_real)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    pub fn get_integer(&self, vrs: &[u32]) -> Result<Vec<i32>, fmi2Status> {
        let mut out = vec![0; vrs.len()];
        let s =
            // SAFETY: `self.c` is a live instance of the crate under test (freed only on
            // drop); both arrays hold `vrs.len()` elements.
            unsafe { (self.api.get_integer)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        if s == OK {
            Ok(out)
        } else {
            Err(s)
        }
    }
    pub fn set_integer(&self, vrs: &[u32], values: &[i32]) -> fmi2Status {
        // SAFETY: `self.c` is a live instance of the crate under test (freed only on drop);
        // both arrays hold `vrs.len()` elements.
        unsafe { (self.api.set_integer)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    pub fn do_step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: `self.c` is a live instance of the crate under test (freed only on drop);
        // every other pointer is to a local that outlives the call.
        unsafe { (self.api.do_step)(self.c, t, h, 0) }
    }
    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> fmi2Status {
        let owned: Vec<CString> = categories
            .iter()
            .map(|c| CString::new(*c).unwrap())
            .collect();
        let ptrs: Vec<fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: `self.c` is a live instance of the crate under test (freed only on drop);
        // `ptrs` holds `ptrs.len()` NUL-terminated strings that outlive the call.
        unsafe { (self.api.set_debug_logging)(self.c, on as i32, ptrs.len(), ptrs.as_ptr()) }
    }
    pub fn get_state(&self) -> fmi2FMUstate {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: `self.c` is a live instance of the crate under test (freed only on drop);
        // every other pointer is to a local that outlives the call.
        assert_eq!(unsafe { (self.api.get_state)(self.c, &mut s) }, OK);
        s
    }
    pub fn set_state(&self, s: fmi2FMUstate) -> fmi2Status {
        // SAFETY: `self.c` is a live instance of the crate under test (freed only on drop);
        // every other pointer is to a local that outlives the call.
        unsafe { (self.api.set_state)(self.c, s) }
    }
    pub fn free_state(&self, mut s: fmi2FMUstate) {
        // SAFETY: `self.c` is a live instance of the crate under test (freed only on drop);
        // every other pointer is to a local that outlives the call.
        assert_eq!(unsafe { (self.api.free_state)(self.c, &mut s) }, OK);
        assert!(s.is_null());
    }
    pub fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        let mut size = 0usize;
        // SAFETY: `self.c` is a live instance of the crate under test (freed only on drop);
        // every other pointer is to a local that outlives the call.
        assert_eq!(unsafe { (self.api.state_size)(self.c, s, &mut size) }, OK);
        let mut bytes = vec![0u8; size];
        assert_eq!(
            // SAFETY: `self.c` is a live instance of the crate under test (freed only on
            // drop); `bytes` holds the given number of bytes and `s` is a state or NULL.
            unsafe { (self.api.serialize)(self.c, s, bytes.as_mut_ptr().cast(), size) },
            OK
        );
        bytes
    }
    pub fn deserialize(&self, bytes: &[u8]) -> Result<fmi2FMUstate, fmi2Status> {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        let st =
            // SAFETY: `self.c` is a live instance of the crate under test (freed only on
            // drop); `bytes` holds the given number of bytes and `s` is a state or NULL.
            unsafe { (self.api.deserialize)(self.c, bytes.as_ptr().cast(), bytes.len(), &mut s) };
        if st == OK {
            Ok(s)
        } else {
            Err(st)
        }
    }
    /// `fmi2GetFMUstate` into `slot` (NULL for a new state), with its status.
    pub fn try_get_state(&self, slot: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: `self.c` is a live instance of the crate under test (freed only on drop);
        // every other pointer is to a local that outlives the call.
        unsafe { (self.api.get_state)(self.c, slot) }
    }
    /// `fmi2FreeFMUstate` of `*slot`, with its status.
    pub fn try_free_state(&self, slot: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: `self.c` is a live instance of the crate under test (freed only on drop);
        // every other pointer is to a local that outlives the call.
        unsafe { (self.api.free_state)(self.c, slot) }
    }
    /// `fmi2SerializedFMUstateSize` of `s`, with its status.
    pub fn try_state_size(&self, s: fmi2FMUstate) -> (fmi2Status, usize) {
        let mut size = 0usize;
        // SAFETY: `self.c` is a live instance of the crate under test (freed only on drop);
        // every other pointer is to a local that outlives the call.
        let st = unsafe { (self.api.state_size)(self.c, s, &mut size) };
        (st, size)
    }
    /// A serialized state of this instance, decoded: `[tag, model, guid, snapshot]`.
    pub fn state_json(&self) -> serde_json::Value {
        let s = self.get_state();
        let bytes = self.serialize(s);
        self.free_state(s);
        serde_json::from_slice(&bytes).expect("a serialized state is JSON")
    }
    /// Deserialize `json` and set it; the status of the first call that fails, or OK.
    pub fn restore_json(&self, json: &serde_json::Value) -> fmi2Status {
        let bytes = serde_json::to_vec(json).unwrap();
        match self.deserialize(&bytes) {
            Ok(s) => {
                let st = self.set_state(s);
                self.free_state(s);
                st
            }
            Err(st) => st,
        }
    }
    pub fn messages(&self) -> Vec<(log::Level, String)> {
        messages(&self.name)
    }
    /// The last message logged, which must exist.
    pub fn last_message(&self) -> String {
        self.messages().last().expect("a logged message").1.clone()
    }
}
