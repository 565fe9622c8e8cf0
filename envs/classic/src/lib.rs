//! The five basic tasks of the benchmark on rapier2d.
//!
//! | name | type | obs | act (a = 1 means) | control step | reference |
//! |---|---|---|---|---|---|
//! | `cartpole` | [`Cartpole`] | 4 | 10 N on the cart | 0.05 s | rllab `box2d/cartpole_env.py` |
//! | `cartpole-swingup` | [`CartpoleSwingup`] | 5 | 10 N on the cart | 0.05 s | rllab `box2d/cartpole_swingup_env.py` |
//! | `mountain-car` | [`MountainCar`] | 2 | 1 N along the car | 0.05 s | rllab `box2d/mountain_car_env.py` |
//! | `acrobot` | [`Acrobot`] | 6 | 50 N m at the elbow | 0.02 s | rllab `box2d/double_pendulum_env.py` |
//! | `double-pendulum` | [`DoublePendulum`] | 8 | 500 N on the cart | 0.02 s | rllab `mujoco/inverted_double_pendulum_env.py` |
//!
//! Each task's documentation puts its definition next to the rllab reference and lists every
//! deviation; `README.md` adds the integration study and speeds. Raw tasks assume clipped, valid
//! actions and never truncate; get them from the registry (`envs::make`), which wraps them in
//! [`envs_core::Checked`] (validation, clipping, the 500-step horizon, blow-up detection).
//!
//! Each task is a [`ClassicTask`] (its reset distribution, observation, reward and termination)
//! on a [`ClassicModel`] (its rapier world and state) inside the generic [`Classic`]
//! environment, e.g. `Cartpole = Classic<CartpoleTask>` on the `CartpoleModel` that
//! `CartpoleSwingup` shares.
//!
//! Physics: the chains (cart-poles, acrobot, double pendulum) are reduced-coordinate rapier
//! multibodies without colliders, so joints are exact; the mountain car is a rigid box on a
//! static polyline. Every control step is one rapier step split into
//! `DEFAULT_SUBSTEPS` (4) semi-implicit Euler substeps. Reset noise comes from
//! [`envs_core::EnvRng`] seeded with the seed passed to `reset`, and every reset restores a
//! snapshot of the freshly built world, so trajectories are bitwise functions of the seed and
//! the actions.

mod acrobot;
mod cartpole;
mod cartpole_swingup;
pub mod control;
mod double_pendulum;
mod mountain_car;
mod sim;
mod task;

pub use acrobot::{Acrobot, AcrobotModel, AcrobotState, AcrobotTask};
pub use cartpole::{Cartpole, CartpoleModel, CartpoleState, CartpoleTask};
pub use cartpole_swingup::{CartpoleSwingup, CartpoleSwingupTask};
pub use double_pendulum::{
    DoublePendulum, DoublePendulumModel, DoublePendulumState, DoublePendulumTask,
};
pub use mountain_car::{
    MountainCar, MountainCarModel, MountainCarState, MountainCarTask, track_height,
};
pub use task::{Classic, ClassicModel, ClassicTask, DEFAULT_SUBSTEPS, State};

/// Physical parameters of the cart-pole model, shared by both cart-pole tasks.
pub mod cartpole_params {
    pub use crate::cartpole::{
        CART_HEIGHT, CART_MASS, CART_WIDTH, CONTROL_DT, FORCE_LIMIT, GRAVITY, POLE_INERTIA,
        POLE_LENGTH, POLE_MASS, POLE_WIDTH,
    };
    pub use crate::task::DEFAULT_SUBSTEPS;
}

/// Physical parameters of the mountain car.
pub mod mountain_car_params {
    pub use crate::mountain_car::{
        CAR_DENSITY, CAR_HALF_EXTENTS, CONTROL_DT, FORCE_LIMIT, FRICTION, GOAL_X, GRAVITY,
        MAX_ABS_X, TRACK_VERTICES,
    };
    pub use crate::task::DEFAULT_SUBSTEPS;
}

/// Physical parameters of the acrobot.
pub mod acrobot_params {
    pub use crate::acrobot::{
        CONTROL_DT, GRAVITY, LINK_INERTIA, LINK_LENGTH, LINK_MASS, LINK_WIDTH, MAX_ANGULAR_SPEED,
        TORQUE_LIMIT,
    };
    pub use crate::task::DEFAULT_SUBSTEPS;
}

/// Physical parameters of the inverted double pendulum.
pub mod double_pendulum_params {
    pub use crate::double_pendulum::{
        CART_MASS, CONTROL_DT, GEAR, GRAVITY, JOINT_DAMPING, POLE_INERTIA, POLE_LENGTH, POLE_MASS,
        SLIDER_RANGE, VELOCITY_CLIP,
    };
    pub use crate::task::DEFAULT_SUBSTEPS;
}

use envs_core::{Env, TaskEntry, TaskProtocol, task_table};

/// Every task of this crate, in the order the registry lists them. Registering a task is its
/// file (a [`ClassicTask`], with its protocol) and one line here.
pub const TASKS: [TaskEntry; 5] = [
    task::entry::<CartpoleTask>(),
    task::entry::<CartpoleSwingupTask>(),
    task::entry::<MountainCarTask>(),
    task::entry::<AcrobotTask>(),
    task::entry::<DoublePendulumTask>(),
];

/// Names of the tasks this crate provides.
pub const TASK_NAMES: &[&str] = &task_table::names(&TASKS);

/// Builds the raw (unwrapped) task registered under `name`, or `None` if this crate has none.
pub fn make_raw(name: &str) -> Option<Box<dyn Env>> {
    task_table::find(&TASKS, name).map(|task| (task.make)())
}

/// The protocol of the task registered under `name`, or `None` if this crate has none.
pub fn protocol(name: &str) -> Option<TaskProtocol> {
    task_table::find(&TASKS, name).map(|task| task.protocol)
}
