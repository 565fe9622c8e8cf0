//! Property tests of the loaders of an expert's files: `demos.npz` ([`Demonstrations::load`]
//! and the `.npz` reader under it), `policy.json` (`nn::io::load` of a [`PolicySnapshot`]) and
//! `meta.json` ([`Expert::load`]). Arbitrary bytes, and mutations of valid files (byte flips,
//! truncations, insertions, JSON numbers swapped for hostile ones, array lengths and `.npy`
//! shapes changed), give an error that names the file, or a loaded object that is consistent:
//! never a panic, and never a non-finite value inside what loaded.
//!
//! Cases per property: `PROPTEST_CASES` (default `DEFAULT_CASES` in `common/mutations.rs`, a few
//! seconds in all);
//! `scripts/proptest-long.sh` runs many more (see docs/testing.md). A hang shows as a case that
//! never ends; every loader's loops are bounded by the input's length.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use envs_core::{EnvSpec, TaskFamily};
use faer::Mat;
use imitation::npz::{npy_file, read_npz, write_stored_zip};
use imitation::{
    ACTION_LIMIT, Demonstrations, EvalStats, Expert, ExpertMeta, PolicySnapshot, ReturnSummary,
    TrainingRecord,
};
use nn::{GaussianPolicy, GaussianPolicyConfig, Normalizer, NormalizerConfig};
use proptest::prelude::*;
use proptest::sample::Index;
use rand::SeedableRng;

mod common;
use common::mutations::*;

fn spec() -> EnvSpec {
    EnvSpec {
        name: "toy",
        family: TaskFamily::Basic,
        obs_dim: 3,
        act_dim: 2,
        action_scale: vec![1.0, 2.0],
        horizon: 10,
        control_dt: 0.1,
    }
}

/// A directory of this test process for the property `name`.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("imitation-proptest-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Asserts that a loader's error names `path`.
fn assert_names(error: &impl std::fmt::Display, path: &Path) {
    let msg = error.to_string();
    assert!(
        msg.contains(&path.display().to_string()),
        "the error does not name {}: {msg}",
        path.display()
    );
}

// ---------------------------------------------------------------------------------------------
// demos.npz

/// Three episodes of 4, 3 and 5 steps, with Gaussian-like actions slightly outside [-1, 1].
fn valid_demos() -> Demonstrations {
    let n = 12;
    Demonstrations {
        obs_dim: 3,
        act_dim: 2,
        obs: (0..3 * n).map(|i| (i as f32 * 0.37).sin() * 5.0).collect(),
        acts: (0..2 * n).map(|i| (i as f32 * 0.71).cos() * 1.3).collect(),
        rews: (0..n).map(|i| i as f32 * 0.5 - 1.0).collect(),
        episode_starts: vec![0, 4, 7],
        episode_terminated: vec![false, true, false],
    }
}

/// The bytes of [`valid_demos`] as saved (made once: every case starts from them).
fn valid_demos_bytes() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        let path = scratch("seed").join("demos.npz");
        valid_demos().save(&path).unwrap();
        std::fs::read(path).unwrap()
    })
}

/// What every loaded `Demonstrations` must satisfy; then uses it as the learners do.
fn check_demos(d: &Demonstrations, spec: &EnvSpec) {
    let n = d.len();
    assert_eq!((d.obs_dim, d.act_dim), (spec.obs_dim, spec.act_dim));
    assert_eq!(d.obs.len(), n * d.obs_dim);
    assert_eq!(d.acts.len(), n * d.act_dim);
    assert!(d.obs.iter().chain(&d.rews).all(|x| x.is_finite()));
    assert!(d.acts.iter().all(|a| a.abs() <= ACTION_LIMIT));
    assert_eq!(d.episode_starts.first(), Some(&0));
    assert!(d.episode_starts.windows(2).all(|w| w[0] < w[1]));
    assert!(d.episode_starts.last().is_some_and(|&s| s < n));
    assert_eq!(d.episode_terminated.len(), d.num_episodes());
    assert!(d.episode_returns().iter().all(|r| r.is_finite()));
    let all = d.first_episodes(d.num_episodes()).unwrap();
    assert_eq!(&all, d);
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(0);
    let thin = d.thinned_pairs(3, &mut rng);
    assert_eq!(thin.obs.len(), thin.len() * d.obs_dim);
}

/// Loads `bytes` as `path` and checks the result.
fn load_demos(path: &Path, bytes: &[u8]) {
    std::fs::write(path, bytes).unwrap();
    match Demonstrations::load(path, &spec()) {
        Ok(d) => check_demos(&d, &spec()),
        Err(e) => assert_names(&e, path),
    }
}

/// One array of the valid demonstrations as `.npy` parts: descr, shape and little-endian body.
fn valid_members() -> Vec<(&'static str, &'static str, Vec<usize>, Vec<u8>)> {
    let d = valid_demos();
    let f32s = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    vec![
        ("obs", "<f4", vec![12, 3], f32s(&d.obs)),
        ("acts", "<f4", vec![12, 2], f32s(&d.acts)),
        ("rews", "<f4", vec![12], f32s(&d.rews)),
        (
            "episode_starts",
            "<i8",
            vec![3],
            d.episode_starts
                .iter()
                .flat_map(|&s| (s as i64).to_le_bytes())
                .collect(),
        ),
        (
            "episode_terminated",
            "|b1",
            vec![3],
            d.episode_terminated.iter().map(|&t| u8::from(t)).collect(),
        ),
    ]
}

/// How one member is changed before it is zipped (with a correct CRC).
#[derive(Clone, Debug)]
enum MemberChange {
    Keep,
    /// Another element type.
    Descr(&'static str),
    /// Another shape, written as this text inside `'shape': ...`.
    Shape(String),
    /// Fortran order.
    Fortran,
    /// The body changed (element values, length).
    Body(Vec<Mutation>),
    /// Raw header bytes changed (the header may stop being text or a dict).
    Header(Vec<Mutation>),
    /// One element set to this f32 (non-finite, huge, an action out of bounds) or i64.
    Element(Index, f32),
    /// Left out of the archive.
    Missing,
}

fn dimension() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => (0usize..15).prop_map(|d| d.to_string()),
        1 => proptest::sample::select(&[
            "-1",
            "4294967296",
            "4611686018427387904",
            "18446744073709551615",
            "18446744073709551616",
            "1e3",
            "",
            "x",
            "é",
        ][..])
        .prop_map(str::to_owned),
    ]
}

fn shape_text() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => proptest::collection::vec(dimension(), 0..4).prop_map(|d| match d.len() {
            1 => format!("({},)", d[0]),
            _ => format!("({})", d.join(", ")),
        }),
        1 => proptest::collection::vec(any::<char>(), 0..8).prop_map(|c| c.into_iter().collect()),
        1 => proptest::sample::select(&[")", "(", "(3,", "()", "(12, 3)) ", "(é)", "é(3,)"][..])
            .prop_map(str::to_owned),
    ]
}

fn member_change() -> impl Strategy<Value = MemberChange> {
    prop_oneof![
        6 => Just(MemberChange::Keep),
        1 => proptest::sample::select(&["<f4", "<f8", "<i8", "|b1", "<i4", ">f4", "<U3", "", "<"][..])
            .prop_map(MemberChange::Descr),
        2 => shape_text().prop_map(MemberChange::Shape),
        1 => Just(MemberChange::Fortran),
        2 => proptest::collection::vec(mutation(), 1..4).prop_map(MemberChange::Body),
        1 => proptest::collection::vec(mutation(), 1..4).prop_map(MemberChange::Header),
        2 => (
            any::<Index>(),
            proptest::sample::select(&[
                f32::NAN,
                f32::INFINITY,
                f32::NEG_INFINITY,
                f32::MAX,
                -1.5,
                10.0,
                10.001,
                -11.0,
                1e30,
            ][..])
        )
            .prop_map(|(i, x)| MemberChange::Element(i, x)),
        1 => Just(MemberChange::Missing),
    ]
}

fn npy_member(descr: &str, shape: &[usize], body: &[u8], change: &MemberChange) -> Option<Vec<u8>> {
    let shape_of = |s: &[usize]| match s.len() {
        1 => format!("({},)", s[0]),
        _ => format!(
            "({})",
            s.iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let header = |descr: &str, fortran: &str, shape: &str| {
        format!("{{'descr': '{descr}', 'fortran_order': {fortran}, 'shape': {shape}, }}")
    };
    let plain = header(descr, "False", &shape_of(shape));
    Some(match change {
        MemberChange::Keep => npy_file(&plain, body),
        MemberChange::Descr(d) => npy_file(&header(d, "False", &shape_of(shape)), body),
        MemberChange::Shape(s) => npy_file(&header(descr, "False", s), body),
        MemberChange::Fortran => npy_file(&header(descr, "True", &shape_of(shape)), body),
        MemberChange::Body(ms) => {
            let mut b = body.to_vec();
            ms.iter().for_each(|m| apply(&mut b, m));
            npy_file(&plain, &b)
        }
        MemberChange::Header(ms) => {
            let mut bytes = npy_file(&plain, body);
            let mut head = bytes[10..bytes.len() - body.len()].to_vec();
            ms.iter().for_each(|m| apply(&mut head, m));
            bytes.truncate(8);
            bytes.extend_from_slice(&(head.len() as u16).to_le_bytes());
            bytes.extend_from_slice(&head);
            bytes.extend_from_slice(body);
            bytes
        }
        MemberChange::Element(i, x) => {
            let mut b = body.to_vec();
            let width = if descr == "|b1" { 1 } else { 4 };
            if b.len() >= width {
                let at = i.index(b.len() / width) * width;
                if descr == "<i8" {
                    let at = i.index(b.len() / 8) * 8;
                    b[at..at + 8].copy_from_slice(&(*x as i64).to_le_bytes());
                } else if width == 4 {
                    b[at..at + 4].copy_from_slice(&x.to_le_bytes());
                } else {
                    b[at] = *x as u8;
                }
            }
            npy_file(&plain, &b)
        }
        MemberChange::Missing => return None,
    })
}

proptest! {
    #![proptest_config(config())]

    /// Arbitrary bytes, and arbitrary bytes ending in an end-of-central-directory record that
    /// points anywhere, are refused by the `.npz` reader or parsed into arrays whose element
    /// counts match their shapes.
    #[test]
    fn the_npz_reader_survives_arbitrary_bytes(
        mut bytes in proptest::collection::vec(any::<u8>(), 0..2048),
        eocd in proptest::option::of((any::<u16>(), any::<u32>(), any::<u32>())),
    ) {
        if let Some((entries, size, offset)) = eocd {
            bytes.extend_from_slice(&[0x50, 0x4b, 5, 6, 0, 0, 0, 0]);
            bytes.extend_from_slice(&entries.to_le_bytes());
            bytes.extend_from_slice(&entries.to_le_bytes());
            bytes.extend_from_slice(&size.to_le_bytes());
            bytes.extend_from_slice(&offset.to_le_bytes());
            bytes.extend_from_slice(&[0, 0]);
        }
        if let Ok(arrays) = read_npz(&bytes) {
            for a in arrays.values() {
                let count = a.shape.iter().try_fold(1usize, |n, &d| n.checked_mul(d));
                let len = match &a.data {
                    imitation::npz::ArrayData::F32(v) => v.len(),
                    imitation::npz::ArrayData::F64(v) => v.len(),
                    imitation::npz::ArrayData::I64(v) => v.len(),
                    imitation::npz::ArrayData::Bool(v) => v.len(),
                };
                prop_assert_eq!(count, Some(len));
            }
        }
    }

    /// Arbitrary bytes under the name of a demonstrations file are refused naming the file.
    #[test]
    fn arbitrary_bytes_are_no_demonstrations(
        bytes in proptest::collection::vec(any::<u8>(), 0..2048),
    ) {
        let path = scratch("demos-arbitrary").join("demos.npz");
        std::fs::write(&path, &bytes).unwrap();
        let e = Demonstrations::load(&path, &spec()).unwrap_err();
        assert_names(&e, &path);
    }

    /// Byte-level damage to a valid archive (its zip structure, CRCs and members).
    #[test]
    fn damaged_demonstrations_are_refused_or_consistent(
        mutations in proptest::collection::vec(mutation(), 1..6),
    ) {
        let mut bytes = valid_demos_bytes().to_vec();
        mutations.iter().for_each(|m| apply(&mut bytes, m));
        load_demos(&scratch("demos-damaged").join("demos.npz"), &bytes);
    }

    /// Archives whose members were changed and zipped again with correct CRCs, so that the
    /// `.npy` parser and the checks on the arrays see the changes: other element types and
    /// shapes (including ones whose sizes overflow), damaged headers and bodies, non-finite
    /// values, actions out of bounds, missing arrays.
    #[test]
    fn demonstrations_with_changed_arrays_are_refused_or_consistent(
        changes in proptest::collection::vec(member_change(), 5),
    ) {
        let members: Vec<(String, Vec<u8>)> = valid_members()
            .iter()
            .zip(&changes)
            .filter_map(|((name, descr, shape, body), change)| {
                npy_member(descr, shape, body, change).map(|m| (format!("{name}.npy"), m))
            })
            .collect();
        load_demos(&scratch("demos-members").join("demos.npz"), &write_stored_zip(&members));
    }
}

#[test]
fn unchanged_members_zip_into_the_saved_file() {
    // Without this, the member-level property could be testing only broken archives.
    let members: Vec<(String, Vec<u8>)> = valid_members()
        .iter()
        .map(|(name, descr, shape, body)| {
            let m = npy_member(descr, shape, body, &MemberChange::Keep).unwrap();
            (format!("{name}.npy"), m)
        })
        .collect();
    assert!(write_stored_zip(&members) == valid_demos_bytes());
}

// ---------------------------------------------------------------------------------------------
// policy.json

fn valid_snapshot() -> PolicySnapshot {
    let mut rng = nn::Rng::seed_from_u64(7);
    let mut pc = GaussianPolicyConfig::new(3, 2);
    pc.hidden = vec![5, 4];
    let mut policy = GaussianPolicy::new(&pc, &mut rng);
    policy.log_std_mut().copy_from_slice(&[-0.5, 0.25]);
    let mut obs_normalizer = Normalizer::new(3, NormalizerConfig::default());
    obs_normalizer.update(Mat::from_fn(6, 3, |i, j| (i * 3 + j) as f32 * 0.7 - 2.0).as_ref());
    obs_normalizer.freeze();
    PolicySnapshot {
        policy,
        obs_normalizer,
    }
}

/// The bytes of [`valid_snapshot`] as `nn::io::save` writes them (made once).
fn valid_policy_bytes() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        let path = scratch("seed").join("policy.json");
        nn::io::save(&valid_snapshot(), &path).unwrap();
        std::fs::read(path).unwrap()
    })
}

/// What every loaded snapshot must satisfy; then acts with it as an evaluation does.
fn check_snapshot(s: &PolicySnapshot) {
    let (obs_dim, act_dim) = (s.policy.obs_dim(), s.policy.act_dim());
    assert_eq!(s.obs_normalizer.dim(), obs_dim);
    assert!(s.policy.params().iter().all(|x| x.is_finite()));
    assert!(s.obs_normalizer.mean().iter().all(|x| x.is_finite()));
    assert!(
        s.obs_normalizer
            .std()
            .iter()
            .all(|x| x.is_finite() && *x > 0.0)
    );
    // A finite observation normalises to finite inputs, whatever the statistics.
    let mut x = Mat::from_fn(2, obs_dim, |i, j| [0.0, 1e30, -3.5][(i + j) % 3]);
    s.obs_normalizer.normalize(x.as_mut());
    assert!(
        (0..2).all(|i| (0..obs_dim).all(|j| x[(i, j)].is_finite())),
        "a finite observation normalised to a non-finite value"
    );
    let mu = s.policy.mean_action(x.as_ref());
    assert_eq!((mu.nrows(), mu.ncols()), (2, act_dim));
    let mut rng = nn::Rng::seed_from_u64(1);
    let a = s.policy.sample(x.as_ref(), &mut rng);
    assert_eq!((a.nrows(), a.ncols()), (2, act_dim));
}

proptest! {
    #![proptest_config(config())]

    /// Arbitrary bytes, and arbitrary text inside a valid envelope, are refused naming the file.
    #[test]
    fn arbitrary_bytes_are_no_policy(
        bytes in proptest::collection::vec(any::<u8>(), 0..1024),
        wrapped in any::<bool>(),
    ) {
        let path = scratch("policy-arbitrary").join("policy.json");
        let mut file = bytes.clone();
        if wrapped {
            file = br#"{"format":"ebgail-nn","version":1,"kind":"policy_snapshot","data":"#.to_vec();
            file.extend_from_slice(&bytes);
            file.push(b'}');
        }
        std::fs::write(&path, &file).unwrap();
        match nn::io::load::<PolicySnapshot>(&path) {
            Ok(s) => check_snapshot(&s),
            Err(e) => assert_names(&e, &path),
        }
    }

    /// A valid `policy.json` with bytes damaged, numbers swapped for hostile ones (huge,
    /// negative, out of range, not numbers) and arrays lengthened or shortened.
    #[test]
    fn damaged_policies_are_refused_or_consistent(mutations in json_file_mutations()) {
        let path = scratch("policy-damaged").join("policy.json");
        std::fs::write(&path, apply_all(valid_policy_bytes(), &mutations)).unwrap();
        match nn::io::load::<PolicySnapshot>(&path) {
            Ok(s) => check_snapshot(&s),
            Err(e) => assert_names(&e, &path),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// meta.json

fn summary(mean: f64) -> ReturnSummary {
    let eval = EvalStats {
        mean_return: mean,
        std_return: 1.5,
        returns: vec![mean - 1.5, mean + 1.5],
        lengths: vec![10, 10],
        terminated: vec![false, true],
    };
    ReturnSummary::from_eval(&eval, 1_000_000)
}

fn valid_meta() -> ExpertMeta {
    let demos = valid_demos();
    ExpertMeta {
        task: "toy".into(),
        obs_dim: 3,
        act_dim: 2,
        expert: summary(95.25),
        random: summary(-12.5),
        demo_returns: demos.episode_returns(),
        rejected_demos: 0,
        criterion: "every episode runs to the time limit".into(),
        solved: true,
        training: TrainingRecord {
            iterations: 12,
            env_steps: 60_000,
            wall_seconds: 3.25,
            seed: 0,
            threads: 2,
            command: "compare expert --task toy".into(),
            commit: "abc1234".into(),
            method: None,
            resumed_at: vec![4],
            physics: None,
        },
    }
}

/// A toy expert directory with a valid policy and demonstrations.
fn expert_dir(name: &str) -> PathBuf {
    let dir = scratch(name);
    std::fs::write(dir.join("policy.json"), valid_policy_bytes()).unwrap();
    std::fs::write(dir.join("demos.npz"), valid_demos_bytes()).unwrap();
    dir
}

/// The pretty-printed [`valid_meta`], as `compare expert` writes it (made once).
fn valid_meta_text() -> &'static str {
    static TEXT: OnceLock<String> = OnceLock::new();
    TEXT.get_or_init(|| serde_json::to_string_pretty(&valid_meta()).unwrap())
}

proptest! {
    #![proptest_config(config())]

    /// A valid `meta.json` with bytes damaged, returns and counts swapped for hostile values
    /// and arrays lengthened or shortened: refused naming the file, or an expert whose scaled
    /// score is finite and increasing.
    #[test]
    fn damaged_metadata_is_refused_or_consistent(mutations in json_file_mutations()) {
        static DIR: OnceLock<PathBuf> = OnceLock::new();
        let dir = DIR.get_or_init(|| expert_dir("meta-damaged"));
        let path = dir.join("meta.json");
        std::fs::write(&path, apply_all(valid_meta_text().as_bytes(), &mutations)).unwrap();
        match Expert::load(dir, &spec()) {
            Ok(expert) => {
                let m = &expert.meta;
                prop_assert!(m.expert.mean.is_finite() && m.random.mean.is_finite());
                prop_assert!(m.expert.mean > m.random.mean);
                let (zero, one) = (expert.scaled_score(m.random.mean), expert.scaled_score(m.expert.mean));
                prop_assert!(zero.abs() < 1e-9 && (one - 1.0).abs() < 1e-9, "{} {}", zero, one);
                check_snapshot(&expert.snapshot);
                check_demos(&expert.demos, &spec());
            }
            Err(e) => assert_names(&e, &path),
        }
    }
}

#[test]
fn the_valid_files_of_the_properties_load() {
    // Without this, each property could pass by seeding it with a file that never loads.
    let dir = expert_dir("valid");
    std::fs::write(dir.join("meta.json"), valid_meta_text()).unwrap();
    let expert = Expert::load(&dir, &spec()).unwrap();
    assert_eq!(expert.snapshot, valid_snapshot());
    assert_eq!(expert.demos, valid_demos());
    assert_eq!(expert.meta, valid_meta());
    check_snapshot(&expert.snapshot);
    check_demos(&expert.demos, &spec());
}
