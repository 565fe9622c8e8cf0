//! A binary built with the MuJoCo backend on a machine without the library: making a task is an
//! error that names the task, the library tried and how to install it, not a crash. Its own
//! test binary, since a process opens the library once.
#![cfg(feature = "mujoco")]

#[test]
fn a_missing_library_is_an_error_that_says_how_to_install_it() {
    // SAFETY: the only test of this binary, so no other thread reads the environment.
    unsafe { std::env::set_var("MUJOCO_DIR", "/nonexistent/mujoco") };
    let Some(Err(error)) = envs_mujoco::make_raw("hopper-mujoco") else {
        panic!("hopper-mujoco should fail without its library");
    };
    let message = error.to_string();
    for part in [
        "hopper-mujoco",
        "/nonexistent/mujoco/libmujoco.so.4.2.0",
        "scripts/mujoco-setup.sh",
    ] {
        assert!(message.contains(part), "{message} should name {part}");
    }
}
