//! Save/load: bitwise round trips and the errors for bad files, each naming the file.

use std::path::PathBuf;

use faer::Mat;
use nn::{
    Activation, Adam, AdamConfig, GaussianPolicy, GaussianPolicyConfig, Mlp, MlpConfig, NnError,
    Normalizer, NormalizerConfig, Rng,
};
use rand::{Rng as _, SeedableRng};

/// A fresh directory per test under the system temp dir.
fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("nn-io-test-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn bits(xs: &[f32]) -> Vec<u32> {
    xs.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn round_trips_are_bitwise_exact() {
    let d = dir("roundtrip");
    let mut rng = Rng::seed_from_u64(0);
    let mut mlp = Mlp::new(&MlpConfig::new(vec![5, 9, 4], Activation::Relu), &mut rng);
    // Awkward values: subnormal, extremes, values that need 9 significant digits.
    let mut p = mlp.params();
    p[0] = 1e-45;
    p[1] = f32::MAX;
    p[2] = -f32::MIN_POSITIVE;
    p[3] = 0.1 + 0.2;
    p[4] = -0.0;
    for x in p.iter_mut().skip(5) {
        *x = rng.random_range(-1.0f32..1.0) * 10f32.powi(rng.random_range(-30..30));
    }
    mlp.set_params(&p);
    mlp.save(d.join("mlp.json")).unwrap();
    let back = Mlp::load(d.join("mlp.json")).unwrap();
    assert_eq!(bits(&back.params()), bits(&mlp.params()));
    assert_eq!(back.sizes(), mlp.sizes());
    assert_eq!(back.activation(), Activation::Relu);
    assert!(
        !d.join("mlp.json.tmp").exists(),
        "temporary file left behind"
    );

    let mut policy = GaussianPolicy::new(&GaussianPolicyConfig::new(6, 2), &mut rng);
    policy.log_std_mut()[1] = -0.123_456_79;
    policy.save(d.join("policy.json")).unwrap();
    let back = GaussianPolicy::load(d.join("policy.json")).unwrap();
    assert_eq!(bits(&back.params()), bits(&policy.params()));

    let mut norm = Normalizer::new(3, NormalizerConfig::default());
    norm.update(Mat::from_fn(10, 3, |i, j| (i * j) as f32 * 0.37).as_ref());
    norm.save(d.join("norm.json")).unwrap();
    assert_eq!(Normalizer::load(d.join("norm.json")).unwrap(), norm);

    // Adam state survives: continuing after a reload gives the same parameters bitwise.
    let mut adam = Adam::new(
        AdamConfig {
            lr: 0.01,
            ..Default::default()
        },
        3,
    );
    let mut params = vec![1.0f32, -2.0, 0.5];
    adam.step(&mut params, &[0.3, -0.1, 2.0]);
    adam.save(d.join("adam.json")).unwrap();
    let mut adam2 = Adam::load(d.join("adam.json")).unwrap();
    assert_eq!(adam2, adam);
    let mut params2 = params.clone();
    adam.step(&mut params, &[0.1, 0.2, -0.3]);
    adam2.step(&mut params2, &[0.1, 0.2, -0.3]);
    assert_eq!(bits(&params), bits(&params2));
    assert_eq!(adam2.step_count(), 2);
    std::fs::remove_dir_all(&d).unwrap();
}

/// Asserts that the error message names the file and contains `what`.
fn assert_names(err: &NnError, path: &std::path::Path, what: &str) {
    let msg = err.to_string();
    assert!(
        msg.contains(&path.display().to_string()),
        "no path in: {msg}"
    );
    assert!(msg.contains(what), "expected {what:?} in: {msg}");
}

#[test]
fn bad_files_give_errors_naming_the_file() {
    let d = dir("bad");
    let mlp = Mlp::new(
        &MlpConfig::new(vec![3, 4, 2], Activation::Tanh),
        &mut Rng::seed_from_u64(1),
    );
    let good = d.join("good.json");
    mlp.save(&good).unwrap();
    let text = std::fs::read_to_string(&good).unwrap();

    // Truncated.
    let p = d.join("truncated.json");
    std::fs::write(&p, &text[..text.len() / 2]).unwrap();
    let e = Mlp::load(&p).unwrap_err();
    assert!(matches!(e, NnError::Parse { .. }), "{e}");
    assert_names(&e, &p, "truncated or corrupted");

    // Corrupted (a number replaced by a string).
    let p = d.join("corrupt.json");
    std::fs::write(&p, text.replacen("\"params\":[", "\"params\":[\"x\",", 1)).unwrap();
    let e = Mlp::load(&p).unwrap_err();
    assert!(matches!(e, NnError::Parse { .. }), "{e}");
    assert_names(&e, &p, "corrupt");

    // Wrong version.
    let p = d.join("version.json");
    std::fs::write(&p, text.replacen("\"version\":1", "\"version\":2", 1)).unwrap();
    let e = Mlp::load(&p).unwrap_err();
    assert!(matches!(e, NnError::WrongVersion { found: 2, .. }), "{e}");
    assert_names(&e, &p, "version 2");

    // Wrong format.
    let p = d.join("format.json");
    std::fs::write(&p, text.replacen("ebgail-nn", "something-else", 1)).unwrap();
    let e = Mlp::load(&p).unwrap_err();
    assert!(matches!(e, NnError::WrongFormat { .. }), "{e}");
    assert_names(&e, &p, "something-else");

    // Wrong kind: an MLP file loaded as a policy.
    let e = GaussianPolicy::load(&good).unwrap_err();
    assert!(matches!(e, NnError::WrongKind { .. }), "{e}");
    assert_names(&e, &good, "\"mlp\"");

    // Shape mismatch: the stored weights do not fit the (edited) layer sizes.
    let p = d.join("shape.json");
    std::fs::write(
        &p,
        text.replacen("\"sizes\":[3,4,2]", "\"sizes\":[3,5,2]", 1),
    )
    .unwrap();
    let e = Mlp::load(&p).unwrap_err();
    assert!(matches!(e, NnError::Inconsistent { .. }), "{e}");
    assert_names(&e, &p, "need 32");

    // Policy whose log-std does not match the action width.
    let policy = GaussianPolicy::new(&GaussianPolicyConfig::new(2, 3), &mut Rng::seed_from_u64(2));
    let pp = d.join("policy.json");
    policy.save(&pp).unwrap();
    let ptext = std::fs::read_to_string(&pp).unwrap();
    let p = d.join("policy_shape.json");
    std::fs::write(
        &p,
        ptext.replacen("\"log_std\":[0.0,0.0,0.0]", "\"log_std\":[0.0,0.0]", 1),
    )
    .unwrap();
    let e = GaussianPolicy::load(&p).unwrap_err();
    assert!(matches!(e, NnError::Inconsistent { .. }), "{e}");
    assert_names(&e, &p, "2 log-std entries");

    // Missing file.
    let p = d.join("missing.json");
    let e = Mlp::load(&p).unwrap_err();
    assert!(matches!(e, NnError::Io { .. }), "{e}");
    assert_names(&e, &p, "I/O");

    // Non-finite parameters are refused at save time (JSON would store null).
    let mut bad = mlp.clone();
    let mut q = bad.params();
    q[0] = f32::NAN;
    bad.set_params(&q);
    let p = d.join("nan.json");
    let e = bad.save(&p).unwrap_err();
    assert!(matches!(e, NnError::Encode { .. }), "{e}");
    assert_names(&e, &p, "NaN");
    std::fs::remove_dir_all(&d).unwrap();
}
