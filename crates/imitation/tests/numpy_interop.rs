//! Archives written by numpy itself load, so users can hand-make or edit demonstrations.

use std::path::Path;

use envs_core::{EnvSpec, TaskFamily};
use imitation::Demonstrations;

/// `tests/data/numpy_savez.npz` was written by numpy 2 with:
/// `np.savez(f, obs=np.ones((3, 2), np.float32), acts=np.zeros((3, 1), np.float32),
///  rews=np.ones(3, np.float32), episode_starts=np.array([0, 2]),
///  episode_terminated=np.array([True, False]))`
#[test]
fn an_archive_written_by_numpy_savez_loads() {
    let spec = EnvSpec {
        name: "toy",
        family: TaskFamily::Basic,
        obs_dim: 2,
        act_dim: 1,
        action_scale: vec![1.0],
        horizon: 10,
        control_dt: 0.1,
    };
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/numpy_savez.npz");
    let d = Demonstrations::load(&path, &spec).unwrap();
    assert_eq!(d.obs, vec![1.0; 6]);
    assert_eq!(d.acts, vec![0.0; 3]);
    assert_eq!(d.episode_starts, vec![0, 2]);
    assert_eq!(d.episode_terminated, vec![true, false]);
    assert_eq!(d.episode_returns(), vec![2.0, 1.0]);
}
