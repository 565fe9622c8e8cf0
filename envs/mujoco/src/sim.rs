//! One MuJoCo simulation, safely: a compiled model shared by every copy of a task, and the data
//! each copy steps. All calls go through `shim.c`.

use std::collections::HashMap;
use std::ffi::{CString, c_char, c_int};
use std::sync::{Arc, Mutex, OnceLock};

#[repr(C)]
struct MjModel {
    _opaque: [u8; 0],
}
#[repr(C)]
struct MjData {
    _opaque: [u8; 0],
}

/// `ebg_view` of `shim.c`: sizes, and pointers into the model and the data.
#[repr(C)]
struct View {
    nq: i64,
    nv: i64,
    nu: i64,
    nbody: i64,
    timestep: f64,
    qpos0: *const f64,
    body_mass: *const f64,
    ctrlrange: *const f64,
    gear: *const f64,
    qpos: *mut f64,
    qvel: *mut f64,
    ctrl: *mut f64,
    xpos: *const f64,
    xipos: *const f64,
    cinert: *const f64,
    cvel: *const f64,
    qfrc_actuator: *const f64,
    cfrc_ext: *const f64,
}

unsafe extern "C" {
    fn ebg_open(path: *const c_char, error: *mut c_char, error_size: c_int) -> c_int;
    fn ebg_header_version() -> c_int;
    fn ebg_load(
        name: *const c_char,
        xml: *const c_char,
        length: c_int,
        error: *mut c_char,
        error_size: c_int,
    ) -> *mut MjModel;
    fn ebg_delete_model(model: *mut MjModel);
    fn ebg_make_data(model: *const MjModel, view: *mut View) -> *mut MjData;
    fn ebg_delete_data(data: *mut MjData);
    fn ebg_reset_to(model: *const MjModel, data: *mut MjData, qpos: *const f64, qvel: *const f64);
    fn ebg_step(model: *const MjModel, data: *mut MjData, frames: c_int);
    fn ebg_warnings(data: *const MjData) -> c_int;
}

/// The MuJoCo version the crate is compiled against and runs (`mjVERSION_HEADER`, 4002000 for
/// 4.2.0).
pub fn header_version() -> u32 {
    // SAFETY: returns a constant.
    unsafe { ebg_header_version() as u32 }
}

/// The pinned version as run files record it: `4.2.0`.
pub fn version_string() -> String {
    let v = header_version();
    format!("{}.{}.{}", v / 1_000_000, v / 1_000 % 1_000, v % 1_000)
}

/// Where the library is opened from: `MUJOCO_DIR` at run time (the pip package's folder or a
/// release's), else the library the crate was built against.
fn library_path() -> String {
    let name = format!("libmujoco.so.{}", version_string());
    if let Some(dir) = std::env::var_os("MUJOCO_DIR") {
        let dir = std::path::PathBuf::from(dir);
        let lib = dir.join("lib").join(&name);
        return if lib.exists() { lib } else { dir.join(&name) }
            .display()
            .to_string();
    }
    env!("EBGAIL_MUJOCO_LIBRARY").to_owned()
}

/// Opens the MuJoCo library once per process.
///
/// # Errors
/// Why the library could not be opened (missing, or of another version), with how to install
/// the pinned one.
pub fn open() -> Result<(), String> {
    static OPENED: OnceLock<Result<(), String>> = OnceLock::new();
    OPENED
        .get_or_init(|| {
            let path = library_path();
            let c_path = CString::new(path.clone()).map_err(|e| e.to_string())?;
            let mut error = [0 as c_char; 1000];
            // SAFETY: both buffers are valid for the sizes passed; ebg_open is idempotent.
            let status = unsafe { ebg_open(c_path.as_ptr(), error.as_mut_ptr(), 1000) };
            if status == 0 {
                Ok(())
            } else {
                Err(format!(
                    "cannot open MuJoCo {} ({path}): {}; install it with \
                     `scripts/mujoco-setup.sh` or set MUJOCO_DIR to a MuJoCo {} folder",
                    version_string(),
                    c_message(&error),
                    version_string()
                ))
            }
        })
        .clone()
}

fn c_message(buffer: &[c_char]) -> String {
    let bytes: Vec<u8> = buffer
        .iter()
        .take_while(|&&c| c != 0)
        .map(|&c| c as u8)
        .collect();
    String::from_utf8_lossy(&bytes).into_owned()
}

/// A compiled model, read-only once loaded, so copies of a task on other threads share it.
pub struct Model {
    raw: *mut MjModel,
}

// SAFETY: MuJoCo only reads an mjModel while stepping (its documentation allows one model for
// many mjData on many threads); nothing here writes to it after loading.
unsafe impl Send for Model {}
unsafe impl Sync for Model {}

impl Drop for Model {
    fn drop(&mut self) {
        // SAFETY: `raw` came from ebg_load and is dropped once.
        unsafe { ebg_delete_model(self.raw) }
    }
}

impl Model {
    /// The model compiled from `xml` (named `name` in MuJoCo's messages), compiled once per
    /// process and shared.
    ///
    /// # Errors
    /// The library cannot be opened, or MuJoCo refuses the model.
    pub fn shared(name: &'static str, xml: &'static str) -> Result<Arc<Model>, String> {
        static MODELS: OnceLock<Mutex<HashMap<&'static str, Arc<Model>>>> = OnceLock::new();
        open()?;
        let mut models = MODELS
            .get_or_init(Default::default)
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        if let Some(model) = models.get(name) {
            return Ok(model.clone());
        }
        let c_name = CString::new(name).map_err(|e| e.to_string())?;
        let c_xml = CString::new(xml).map_err(|e| e.to_string())?;
        let mut error = [0 as c_char; 1000];
        // SAFETY: the strings and the error buffer are valid for the call; the library is open.
        let raw = unsafe {
            ebg_load(
                c_name.as_ptr(),
                c_xml.as_ptr(),
                xml.len() as c_int,
                error.as_mut_ptr(),
                1000,
            )
        };
        if raw.is_null() {
            return Err(format!("MuJoCo refused {name}: {}", c_message(&error)));
        }
        let model = Arc::new(Model { raw });
        models.insert(name, model.clone());
        Ok(model)
    }
}

/// One copy's simulation state over a shared [`Model`].
pub struct Sim {
    model: Arc<Model>,
    data: *mut MjData,
    view: View,
}

// SAFETY: the data is owned by this value alone; the model is Sync.
unsafe impl Send for Sim {}

impl Drop for Sim {
    fn drop(&mut self) {
        // SAFETY: `data` came from ebg_make_data and is dropped once, before its model.
        unsafe { ebg_delete_data(self.data) }
    }
}

impl Sim {
    /// Fresh data for `model`, at the model's default state.
    pub fn new(model: Arc<Model>) -> Self {
        // SAFETY: all-zero is a valid View (null pointers, zero sizes) until ebg_make_data
        // fills it.
        let mut view: View = unsafe { std::mem::zeroed() };
        // SAFETY: the model is valid; the view is written by the call.
        let data = unsafe { ebg_make_data(model.raw, &mut view) };
        assert!(!data.is_null(), "MuJoCo could not allocate its data");
        Self { model, data, view }
    }

    /// Number of position coordinates.
    pub fn nq(&self) -> usize {
        self.view.nq as usize
    }
    /// Number of degrees of freedom.
    pub fn nv(&self) -> usize {
        self.view.nv as usize
    }
    /// Number of actuators.
    pub fn nu(&self) -> usize {
        self.view.nu as usize
    }
    /// Number of bodies, the world included.
    pub fn nbody(&self) -> usize {
        self.view.nbody as usize
    }
    /// The physics time step (seconds).
    pub fn timestep(&self) -> f64 {
        self.view.timestep
    }

    fn slice(&self, ptr: *const f64, len: usize) -> &[f64] {
        // SAFETY: every pointer of the view points at `len` doubles owned by the model or the
        // data, which live as long as `self`.
        unsafe { std::slice::from_raw_parts(ptr, len) }
    }
    /// The model's default position (`qpos0`).
    pub fn qpos0(&self) -> &[f64] {
        self.slice(self.view.qpos0, self.nq())
    }
    /// Body masses.
    pub fn body_mass(&self) -> &[f64] {
        self.slice(self.view.body_mass, self.nbody())
    }
    /// Each actuator's `(low, high)` control range, flattened.
    pub fn ctrl_range(&self) -> &[f64] {
        self.slice(self.view.ctrlrange, 2 * self.nu())
    }
    /// Each actuator's gear (`nu x 6`; the first entry scales a hinge's torque).
    pub fn gear(&self) -> &[f64] {
        self.slice(self.view.gear, 6 * self.nu())
    }
    /// Positions.
    pub fn qpos(&self) -> &[f64] {
        self.slice(self.view.qpos, self.nq())
    }
    /// Velocities.
    pub fn qvel(&self) -> &[f64] {
        self.slice(self.view.qvel, self.nv())
    }
    /// The control last applied.
    pub fn ctrl(&self) -> &[f64] {
        self.slice(self.view.ctrl, self.nu())
    }
    /// Body frame positions (`nbody x 3`).
    pub fn xpos(&self) -> &[f64] {
        self.slice(self.view.xpos, 3 * self.nbody())
    }
    /// Body centre-of-mass positions (`nbody x 3`).
    pub fn xipos(&self) -> &[f64] {
        self.slice(self.view.xipos, 3 * self.nbody())
    }
    /// Com-based body inertias (`nbody x 10`).
    pub fn cinert(&self) -> &[f64] {
        self.slice(self.view.cinert, 10 * self.nbody())
    }
    /// Com-based body velocities (`nbody x 6`).
    pub fn cvel(&self) -> &[f64] {
        self.slice(self.view.cvel, 6 * self.nbody())
    }
    /// Actuator forces in joint space (`nv`).
    pub fn qfrc_actuator(&self) -> &[f64] {
        self.slice(self.view.qfrc_actuator, self.nv())
    }
    /// Com-based external (contact) forces on each body (`nbody x 6`).
    pub fn cfrc_ext(&self) -> &[f64] {
        self.slice(self.view.cfrc_ext, 6 * self.nbody())
    }
    /// Warnings MuJoCo raised since the last reset (a non-zero count flags an unstable state,
    /// which MuJoCo answers by resetting the data).
    pub fn warnings(&self) -> u32 {
        // SAFETY: the data is valid.
        unsafe { ebg_warnings(self.data) as u32 }
    }

    /// Gymnasium's reset then `set_state(qpos, qvel)`.
    pub fn reset_to(&mut self, qpos: &[f64], qvel: &[f64]) {
        assert_eq!((qpos.len(), qvel.len()), (self.nq(), self.nv()));
        // SAFETY: the lengths were checked against the model's.
        unsafe { ebg_reset_to(self.model.raw, self.data, qpos.as_ptr(), qvel.as_ptr()) }
    }

    /// Gymnasium's `do_simulation(ctrl, frames)`.
    pub fn step(&mut self, ctrl: &[f64], frames: usize) {
        assert_eq!(ctrl.len(), self.nu());
        // SAFETY: `ctrl` has nu entries, as has the data's control array.
        unsafe {
            std::ptr::copy_nonoverlapping(ctrl.as_ptr(), self.view.ctrl, ctrl.len());
            ebg_step(self.model.raw, self.data, frames as c_int);
        }
    }
}
