//! The native backend: SUMO's C++ library (`libsumocpp`, shipped in the eclipse-sumo wheel)
//! called directly from Rust, without Python. A small C shim (`native.cc`, built by build.rs
//! against the wheel's headers) is loaded with `dlopen` into a scope of its own, so that
//! libsumocpp's symbols never interpose those of the Python libsumo module (which carries a
//! copy of the same library) when both backends live in one process.
//!
//! Like libsumo, it holds one simulation per process (SUMO's globals): a second native backend
//! in the same process is refused; parallel simulations run it in worker processes. It reads
//! what the other backends read: the step's events with getters after the advance (they cover
//! every internal step of it) and the watched vehicle's surroundings with a context
//! subscription for that moment alone.

use std::ffi::{CStr, CString, c_char, c_int};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};

use super::{Backend, BackendError, Collision, Control, StepReport, VehicleState, watched_first};
use crate::sumo::SumoArgs;

/// Whether this process holds the native simulation (SUMO's library allows one).
static IN_USE: AtomicBool = AtomicBool::new(false);

/// Whether this process holds its one native simulation now.
pub fn held_here() -> bool {
    IN_USE.load(Ordering::SeqCst)
}

/// The shim's functions, resolved once per process.
struct Shim {
    error: unsafe extern "C" fn() -> *const c_char,
    answer: unsafe extern "C" fn(*mut usize) -> *const u8,
    load: unsafe extern "C" fn(*const *const c_char, usize) -> c_int,
    add_vehicle: unsafe extern "C" fn(
        *const c_char,
        *const *const c_char,
        usize,
        *const c_char,
        *const c_char,
        *const c_char,
        *const c_char,
    ) -> c_int,
    set_speed: unsafe extern "C" fn(*const c_char, f64) -> c_int,
    set_speed_mode: unsafe extern "C" fn(*const c_char, c_int) -> c_int,
    set_lane_change_mode: unsafe extern "C" fn(*const c_char, c_int) -> c_int,
    change_lane: unsafe extern "C" fn(*const c_char, c_int, f64) -> c_int,
    remove: unsafe extern "C" fn(*const c_char) -> c_int,
    step: unsafe extern "C" fn(f64, *const c_char, f64) -> c_int,
    vehicles: unsafe extern "C" fn() -> c_int,
    vehicle_parameter: unsafe extern "C" fn(*const c_char, *const c_char) -> c_int,
    save_state: unsafe extern "C" fn(*const c_char) -> c_int,
    load_state: unsafe extern "C" fn(*const c_char) -> c_int,
    close: unsafe extern "C" fn() -> c_int,
}

/// Where build.rs put the shim, or why it could not build it.
fn shim_path() -> Result<&'static str, String> {
    match (option_env!("COSIM_NATIVE_SHIM"), option_env!("COSIM_NATIVE_UNAVAILABLE")) {
        (Some(path), _) => Ok(path),
        (None, reason) => Err(format!(
            "the native backend was not built ({}); use --backend libsumo or traci",
            reason.unwrap_or("no SUMO C++ library at build time")
        )),
    }
}

/// The SUMO folder whose C++ library the native backend was built against.
pub fn sumo_library_home() -> Option<PathBuf> {
    option_env!("COSIM_NATIVE_SUMO_HOME").map(PathBuf::from)
}

/// Whether the native backend can be used here: its library's path, or why not.
pub fn probe() -> Result<String, BackendError> {
    shim()?;
    Ok(format!("SUMO's C++ library through {}", shim_path().map_err(BackendError::Unavailable)?))
}

fn shim() -> Result<&'static Shim, BackendError> {
    static SHIM: OnceLock<Result<Shim, String>> = OnceLock::new();
    SHIM.get_or_init(|| open_shim(shim_path()?))
        .as_ref()
        .map_err(|e| BackendError::Unavailable(e.clone()))
}

fn open_shim(path: &str) -> Result<Shim, String> {
    let c_path = CString::new(path).map_err(|_| format!("{path}: a NUL in the path"))?;
    // SAFETY: dlopen and dlsym with valid C strings; the handle is never closed, so the
    // resolved functions stay valid for the life of the process.
    unsafe {
        let handle = libc::dlopen(c_path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL);
        if handle.is_null() {
            let reason = CStr::from_ptr(libc::dlerror()).to_string_lossy().into_owned();
            return Err(format!("cannot load the native backend's library {path}: {reason}"));
        }
        macro_rules! resolve {
            ($name:literal) => {{
                let symbol = libc::dlsym(handle, concat!($name, "\0").as_ptr().cast());
                if symbol.is_null() {
                    return Err(format!("{path} has no function {}", $name));
                }
                as_function(symbol)
            }};
        }
        Ok(Shim {
            error: resolve!("cosim_native_error"),
            answer: resolve!("cosim_native_answer"),
            load: resolve!("cosim_native_load"),
            add_vehicle: resolve!("cosim_native_add_vehicle"),
            set_speed: resolve!("cosim_native_set_speed"),
            set_speed_mode: resolve!("cosim_native_set_speed_mode"),
            set_lane_change_mode: resolve!("cosim_native_set_lane_change_mode"),
            change_lane: resolve!("cosim_native_change_lane"),
            remove: resolve!("cosim_native_remove"),
            step: resolve!("cosim_native_step"),
            vehicles: resolve!("cosim_native_vehicles"),
            vehicle_parameter: resolve!("cosim_native_vehicle_parameter"),
            save_state: resolve!("cosim_native_save_state"),
            load_state: resolve!("cosim_native_load_state"),
            close: resolve!("cosim_native_close"),
        })
    }
}

/// A resolved symbol as the function pointer type `F`.
///
/// # Safety
/// The symbol must be a function of that signature.
unsafe fn as_function<F: Copy>(symbol: *mut libc::c_void) -> F {
    assert_eq!(size_of::<F>(), size_of::<*mut libc::c_void>(), "a function pointer");
    // SAFETY: same size, and the caller vouches for the signature.
    unsafe { std::mem::transmute_copy(&symbol) }
}

impl Shim {
    /// The outcome of a shim call by its return code.
    fn check(&self, code: c_int) -> Result<(), BackendError> {
        if code == 0 {
            return Ok(());
        }
        // SAFETY: the shim's error message is a NUL-terminated string it owns.
        let message = unsafe { CStr::from_ptr((self.error)()) }.to_string_lossy();
        let message = format!("SUMO: {message}");
        Err(if code == 1 { BackendError::Refused(message) } else { BackendError::Lost(message) })
    }

    /// The answer of the last call, valid until the next one.
    fn answer(&self) -> Answer<'_> {
        let mut len = 0;
        // SAFETY: the shim's answer buffer holds `len` bytes until the next call, and `&self`
        // (shared by the single backend of this process) is not used for one meanwhile.
        let bytes = unsafe {
            let data = (self.answer)(&mut len);
            if len == 0 { &[][..] } else { std::slice::from_raw_parts(data, len) }
        };
        Answer { bytes }
    }
}

/// A C string for the shim; SUMO's ids and cosim's arguments carry no NUL.
fn c(text: &str) -> Result<CString, BackendError> {
    CString::new(text).map_err(|_| BackendError::Refused(format!("{text:?}: a NUL character")))
}

/// Reads the shim's answer (see native.cc for its layout).
struct Answer<'a> {
    bytes: &'a [u8],
}

impl Answer<'_> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], BackendError> {
        let (head, rest) = self
            .bytes
            .split_first_chunk::<N>()
            .ok_or_else(|| BackendError::Lost("the native backend's answer is cut short".into()))?;
        self.bytes = rest;
        Ok(*head)
    }
    fn f64(&mut self) -> Result<f64, BackendError> {
        Ok(f64::from_le_bytes(self.take()?))
    }
    fn i32(&mut self) -> Result<i32, BackendError> {
        Ok(i32::from_le_bytes(self.take()?))
    }
    fn count(&mut self) -> Result<usize, BackendError> {
        Ok(u32::from_le_bytes(self.take()?) as usize)
    }
    fn string(&mut self) -> Result<String, BackendError> {
        let len = self.count()?;
        if len > self.bytes.len() {
            return Err(BackendError::Lost("the native backend's answer is cut short".into()));
        }
        let (text, rest) = self.bytes.split_at(len);
        self.bytes = rest;
        Ok(String::from_utf8_lossy(text).into_owned())
    }
    fn list<T>(
        &mut self,
        mut item: impl FnMut(&mut Self) -> Result<T, BackendError>,
    ) -> Result<Vec<T>, BackendError> {
        let n = self.count()?;
        (0..n).map(|_| item(self)).collect()
    }
    fn strings(&mut self) -> Result<Vec<String>, BackendError> {
        self.list(Self::string)
    }
    fn vehicle(&mut self) -> Result<VehicleState, BackendError> {
        Ok(VehicleState {
            id: self.string()?,
            x: self.f64()?,
            y: self.f64()?,
            speed: self.f64()?,
            angle: self.f64()?,
            lane: self.string()?,
            lane_index: self.i32()?,
            lane_position: self.f64()?,
            length: self.f64()?,
            width: self.f64()?,
            distance: self.f64()?,
        })
    }
    fn collision(&mut self) -> Result<Collision, BackendError> {
        Ok(Collision {
            collider: self.string()?,
            victim: self.string()?,
            kind: self.string()?,
            lane: self.string()?,
            collider_speed: self.f64()?,
            victim_speed: self.f64()?,
        })
    }
}

pub struct NativeBackend {
    shim: &'static Shim,
    started: bool,
    watched: Option<(CString, f64)>,
    pending: Vec<Control>,
}

impl NativeBackend {
    /// Claims this process's one native simulation.
    pub fn new() -> Result<NativeBackend, BackendError> {
        let shim = shim()?;
        if IN_USE.swap(true, Ordering::SeqCst) {
            return Err(BackendError::Unavailable(
                "the native backend runs one simulation per process and this process already \
                 has one; use worker processes for more simulations at once"
                    .into(),
            ));
        }
        Ok(NativeBackend { shim, started: false, watched: None, pending: Vec::new() })
    }

    fn apply_one(&self, control: &Control) -> Result<(), BackendError> {
        let shim = self.shim;
        // SAFETY (every call below): the shim's functions with valid C strings that outlive
        // the call.
        let code = match control {
            Control::AddVehicle { id, route, vtype, depart_lane, depart_pos, depart_speed } => {
                let edges = route.iter().map(|e| c(e)).collect::<Result<Vec<_>, _>>()?;
                let edge_ptrs: Vec<*const c_char> = edges.iter().map(|e| e.as_ptr()).collect();
                let (pos, speed) = (c(&depart_pos.to_string())?, c(&depart_speed.to_string())?);
                unsafe {
                    (shim.add_vehicle)(
                        c(id)?.as_ptr(),
                        edge_ptrs.as_ptr(),
                        edge_ptrs.len(),
                        c(vtype)?.as_ptr(),
                        c(depart_lane)?.as_ptr(),
                        pos.as_ptr(),
                        speed.as_ptr(),
                    )
                }
            }
            Control::SetSpeed { id, speed } => unsafe { (shim.set_speed)(c(id)?.as_ptr(), *speed) },
            Control::SetSpeedMode { id, mode } => unsafe {
                (shim.set_speed_mode)(c(id)?.as_ptr(), *mode)
            },
            Control::SetLaneChangeMode { id, mode } => unsafe {
                (shim.set_lane_change_mode)(c(id)?.as_ptr(), *mode)
            },
            Control::ChangeLane { id, lane, duration } => unsafe {
                (shim.change_lane)(c(id)?.as_ptr(), c_int::from(*lane), *duration)
            },
            Control::Remove { id } => unsafe { (shim.remove)(c(id)?.as_ptr()) },
        };
        shim.check(code)
    }

    fn loaded(&self) -> Result<(), BackendError> {
        if self.started {
            Ok(())
        } else {
            Err(BackendError::Unavailable("the simulation is not loaded".into()))
        }
    }
}

impl Drop for NativeBackend {
    fn drop(&mut self) {
        let _ = self.close();
        IN_USE.store(false, Ordering::SeqCst);
    }
}

impl Backend for NativeBackend {
    fn load(&mut self, args: &SumoArgs) -> Result<(), BackendError> {
        self.watched = None;
        self.pending.clear();
        let args = args.to_args().iter().map(|a| c(a)).collect::<Result<Vec<_>, _>>()?;
        let pointers: Vec<*const c_char> = args.iter().map(|a| a.as_ptr()).collect();
        // SAFETY: an array of valid C strings that outlive the call.
        let code = unsafe { (self.shim.load)(pointers.as_ptr(), pointers.len()) };
        self.started = code == 0;
        self.shim.check(code)
    }

    fn watch(&mut self, vehicle: &str, radius_m: f64) -> Result<(), BackendError> {
        self.watched = Some((c(vehicle)?, radius_m));
        Ok(())
    }

    fn apply(&mut self, controls: &[Control]) -> Result<(), BackendError> {
        self.pending.extend_from_slice(controls);
        Ok(())
    }

    fn step(&mut self, target_time: f64) -> Result<StepReport, BackendError> {
        self.loaded()?;
        // Like TraCI: every command runs; the first refusal is reported afterwards.
        let refusal =
            std::mem::take(&mut self.pending).iter().find_map(|c| self.apply_one(c).err());
        if let Some(e) = refusal {
            return Err(e);
        }
        let (watched, radius) = match &self.watched {
            Some((id, radius)) => (id.as_ptr(), *radius),
            None => (std::ptr::null(), 0.0),
        };
        // SAFETY: `watched` is null or a C string owned by self for the call.
        self.shim.check(unsafe { (self.shim.step)(target_time, watched, radius) })?;
        let mut answer = self.shim.answer();
        let mut report = StepReport {
            time: answer.f64()?,
            departed: answer.strings()?,
            arrived: answer.strings()?,
            colliding: answer.strings()?,
            teleporting: answer.strings()?,
            collisions: answer.list(Answer::collision)?,
            watched: answer.list(Answer::vehicle)?,
        };
        if let Some((id, _)) = &self.watched {
            watched_first(&mut report.watched, &id.to_string_lossy());
        }
        Ok(report)
    }

    fn vehicles(&mut self) -> Result<Vec<VehicleState>, BackendError> {
        self.loaded()?;
        // SAFETY: a plain call of the shim.
        self.shim.check(unsafe { (self.shim.vehicles)() })?;
        let mut vehicles = self.shim.answer().list(Answer::vehicle)?;
        vehicles.sort_by(|a, b| a.id.cmp(&b.id));
        Ok(vehicles)
    }

    fn vehicle_parameter(&mut self, vehicle: &str, key: &str) -> Result<String, BackendError> {
        self.loaded()?;
        let (vehicle, key) = (c(vehicle)?, c(key)?);
        // SAFETY: valid C strings that outlive the call.
        self.shim
            .check(unsafe { (self.shim.vehicle_parameter)(vehicle.as_ptr(), key.as_ptr()) })?;
        self.shim.answer().string()
    }

    fn save_state(&mut self, path: &Path) -> Result<(), BackendError> {
        self.loaded()?;
        let path = c(&path.to_string_lossy())?;
        // SAFETY: a valid C string that outlives the call.
        self.shim.check(unsafe { (self.shim.save_state)(path.as_ptr()) })
    }

    fn load_state(&mut self, path: &Path) -> Result<f64, BackendError> {
        self.loaded()?;
        self.watched = None;
        self.pending.clear();
        let path = c(&path.to_string_lossy())?;
        // SAFETY: a valid C string that outlives the call.
        self.shim.check(unsafe { (self.shim.load_state)(path.as_ptr()) })?;
        self.shim.answer().f64()
    }

    fn close(&mut self) -> Result<(), BackendError> {
        if !std::mem::take(&mut self.started) {
            return Ok(());
        }
        self.watched = None;
        self.pending.clear();
        // SAFETY: a plain call of the shim.
        self.shim.check(unsafe { (self.shim.close)() })
    }
}
