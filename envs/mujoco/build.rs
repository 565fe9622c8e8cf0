//! Finds the pinned MuJoCo and Gymnasium when the `mujoco` feature is on, and does nothing
//! otherwise (so `cargo test --workspace` needs neither).
//!
//! - MuJoCo's headers and library: `MUJOCO_DIR` (a release folder with `include/mujoco/` and
//!   `lib/`, or the pip package's folder, which holds both), else the `mujoco` package of
//!   `MUJOCO_PYTHON` (default: the virtual environment `scripts/mujoco-setup.sh` makes, then
//!   `python3`).
//! - Gymnasium's v5 model files: `GYMNASIUM_ASSETS`, else the `gymnasium` package of the same
//!   Python. They are compiled into the crate, so a binary does not read them again.
//!
//! Both versions are pinned: a build against others stops with a message that says how to
//! install the pinned ones.
use std::path::{Path, PathBuf};
use std::process::Command;

/// `mjVERSION_HEADER` of the pinned MuJoCo (4.2.0).
const MUJOCO_VERSION: u32 = 4_002_000;
/// The pinned Gymnasium, whose v5 models, rewards and terminations the tasks follow.
const GYMNASIUM_VERSION: &str = "1.4.0";
/// The model files the tasks use, from Gymnasium's `envs/mujoco/assets/`.
const MODELS: &[&str] = &[
    "swimmer.xml",
    "hopper.xml",
    "walker2d_v5.xml",
    "half_cheetah.xml",
    "ant.xml",
    "humanoid.xml",
];
const INSTALL: &str = "install the pinned versions with `scripts/mujoco-setup.sh` (a virtual \
    environment with `pip install mujoco==4.2.0 gymnasium==1.4.0`), or point MUJOCO_DIR at a \
    MuJoCo 4.2.0 folder and GYMNASIUM_ASSETS at Gymnasium 1.4.0's envs/mujoco/assets";

fn main() {
    for var in [
        "MUJOCO_DIR",
        "MUJOCO_PYTHON",
        "GYMNASIUM_ASSETS",
        "EBGAIL_MUJOCO_VENV",
    ] {
        println!("cargo:rerun-if-env-changed={var}");
    }
    println!("cargo:rerun-if-changed=src/shim.c");
    if std::env::var_os("CARGO_FEATURE_MUJOCO").is_none() {
        return;
    }
    if let Err(message) = configure() {
        eprintln!("\nenvs-mujoco: {message}\n\nTo build with `--features mujoco`, {INSTALL}.\n");
        std::process::exit(1);
    }
}

fn configure() -> Result<(), String> {
    let python = python();
    let mujoco = match std::env::var_os("MUJOCO_DIR") {
        Some(dir) => PathBuf::from(dir),
        None => package_dir(&python, "mujoco")?,
    };
    let include = mujoco.join("include");
    let header = include.join("mujoco/mujoco.h");
    let text = std::fs::read_to_string(&header)
        .map_err(|e| format!("no MuJoCo headers at {}: {e}", header.display()))?;
    let version = header_version(&text)
        .ok_or_else(|| format!("{} has no mjVERSION_HEADER", header.display()))?;
    if version != MUJOCO_VERSION {
        return Err(format!(
            "{} is MuJoCo {}, this crate is pinned to {}",
            mujoco.display(),
            dotted(version),
            dotted(MUJOCO_VERSION)
        ));
    }
    let library = library(&mujoco, version)?;
    println!("cargo:rerun-if-changed={}", header.display());
    println!(
        "cargo:rustc-env=EBGAIL_MUJOCO_LIBRARY={}",
        library.display()
    );

    let assets = match std::env::var_os("GYMNASIUM_ASSETS") {
        Some(dir) => PathBuf::from(dir),
        None => {
            let gymnasium = package_dir(&python, "gymnasium")?;
            let init = std::fs::read_to_string(gymnasium.join("__init__.py")).unwrap_or_default();
            let wanted = format!("__version__ = \"{GYMNASIUM_VERSION}\"");
            if !init.contains(&wanted) {
                return Err(format!(
                    "{} is not Gymnasium {GYMNASIUM_VERSION}",
                    gymnasium.display()
                ));
            }
            gymnasium.join("envs/mujoco/assets")
        }
    };
    let out = PathBuf::from(std::env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    for model in MODELS {
        let from = assets.join(model);
        std::fs::copy(&from, out.join(model))
            .map_err(|e| format!("cannot read Gymnasium's model {}: {e}", from.display()))?;
        println!("cargo:rerun-if-changed={}", from.display());
    }

    cc::Build::new()
        .file("src/shim.c")
        .include(&include)
        .warnings(true)
        .compile("ebgail_mujoco_shim");
    println!("cargo:rustc-link-lib=dylib=dl");
    Ok(())
}

/// The Python whose packages are searched: `MUJOCO_PYTHON`, else the setup script's virtual
/// environment if it exists, else `python3`.
fn python() -> PathBuf {
    if let Some(python) = std::env::var_os("MUJOCO_PYTHON") {
        return PathBuf::from(python);
    }
    // The repository's `.venvs/mujoco`, two levels above this crate.
    let repository = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let venv = std::env::var_os("EBGAIL_MUJOCO_VENV")
        .map(PathBuf::from)
        .unwrap_or_else(|| repository.join(".venvs/mujoco"))
        .join("bin/python");
    if venv.exists() {
        venv
    } else {
        PathBuf::from("python3")
    }
}

/// The folder of Python package `name`, found without importing it.
fn package_dir(python: &Path, name: &str) -> Result<PathBuf, String> {
    let script = format!(
        "import importlib.util as u; s = u.find_spec('{name}'); \
         print(s.submodule_search_locations[0] if s else '')"
    );
    let out = Command::new(python)
        .args(["-c", &script])
        .output()
        .map_err(|e| format!("cannot run {}: {e}", python.display()))?;
    let dir = String::from_utf8_lossy(&out.stdout).trim().to_owned();
    if !out.status.success() || dir.is_empty() {
        return Err(format!(
            "{} has no `{name}` package (MUJOCO_DIR and GYMNASIUM_ASSETS are not set)",
            python.display()
        ));
    }
    Ok(PathBuf::from(dir))
}

fn header_version(header: &str) -> Option<u32> {
    header
        .lines()
        .find_map(|line| line.strip_prefix("#define mjVERSION_HEADER"))
        .and_then(|v| v.trim().parse().ok())
}

fn dotted(version: u32) -> String {
    format!(
        "{}.{}.{}",
        version / 1_000_000,
        version / 1_000 % 1_000,
        version % 1_000
    )
}

/// `libmujoco.so.X.Y.Z` beside the headers (the pip package) or in `lib/` (a release).
fn library(dir: &Path, version: u32) -> Result<PathBuf, String> {
    let name = format!("libmujoco.so.{}", dotted(version));
    [dir.join(&name), dir.join("lib").join(&name)]
        .into_iter()
        .find(|p| p.exists())
        .ok_or_else(|| format!("no {name} in {} or its lib/", dir.display()))
}
