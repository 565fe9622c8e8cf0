//! Mutations of files for the loaders' property tests, and the property tests' case count.
//!
//! One file for two crates: imitation's `tests/loader_proptests.rs` (`demos.npz`,
//! `policy.json`, `meta.json`), the experts crate's checkpoint properties (`src/checkpoint.rs`)
//! and compare's run-file and checkpoint properties include it.

#![allow(dead_code)]

use proptest::prelude::*;
use proptest::sample::Index;

/// Cases per property when `PROPTEST_CASES` is not set.
pub const DEFAULT_CASES: u32 = 48;

pub fn config() -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(DEFAULT_CASES);
    ProptestConfig {
        cases,
        ..ProptestConfig::default()
    }
}

/// Numbers and tokens that a corrupted or hand-edited file may hold where a number belongs.
pub const HOSTILE_NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1",
    "2",
    "-1",
    "0.5",
    "-2.5",
    "100000",
    "1e6",
    "1e38",
    "-1e38",
    "3.4028236e38",
    "1e39",
    "-1e39",
    "1e308",
    "-1e308",
    "1e400",
    "1e-45",
    "1e-400",
    "2147483648",
    "4294967296",
    "9223372036854775807",
    "9223372036854775808",
    "18446744073709551615",
    "18446744073709551616",
    "-9223372036854775809",
    "NaN",
    "Infinity",
    "-Infinity",
    "null",
    "true",
    "\"1\"",
    "[]",
    "{}",
];

/// One change to a file's bytes; positions are fractions of the current length.
#[derive(Clone, Debug)]
pub enum Mutation {
    /// XOR one byte with a non-zero mask.
    Flip(Index, u8),
    /// Keep only a prefix.
    Truncate(Index),
    /// Insert bytes.
    Insert(Index, Vec<u8>),
    /// Remove up to this many bytes.
    Remove(Index, usize),
    /// Copy a span of up to this many bytes to another place.
    Duplicate(Index, usize, Index),
}

pub fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => (any::<Index>(), 1..=255u8).prop_map(|(i, m)| Mutation::Flip(i, m)),
        1 => any::<Index>().prop_map(Mutation::Truncate),
        2 => (any::<Index>(), proptest::collection::vec(any::<u8>(), 1..8))
            .prop_map(|(i, b)| Mutation::Insert(i, b)),
        2 => (any::<Index>(), 1..64usize).prop_map(|(i, n)| Mutation::Remove(i, n)),
        1 => (any::<Index>(), 1..64usize, any::<Index>())
            .prop_map(|(i, n, j)| Mutation::Duplicate(i, n, j)),
    ]
}

pub fn apply(bytes: &mut Vec<u8>, m: &Mutation) {
    let len = bytes.len();
    match m {
        Mutation::Flip(i, mask) if len > 0 => bytes[i.index(len)] ^= mask,
        Mutation::Truncate(i) => bytes.truncate(i.index(len + 1)),
        Mutation::Insert(i, b) => {
            let at = i.index(len + 1);
            bytes.splice(at..at, b.iter().copied());
        }
        Mutation::Remove(i, n) if len > 0 => {
            let at = i.index(len);
            bytes.drain(at..(at + n).min(len));
        }
        Mutation::Duplicate(i, n, j) if len > 0 => {
            let at = i.index(len);
            let span = bytes[at..(at + n).min(len)].to_vec();
            let to = j.index(len + 1);
            bytes.splice(to..to, span);
        }
        _ => {}
    }
}

/// One change to a JSON text's numbers: the `Index`-th number token.
#[derive(Clone, Debug)]
pub enum JsonMutation {
    /// Replace it with a hostile token.
    Replace(Index, &'static str),
    /// Remove it from its array (a shape changed by one element).
    Drop(Index),
    /// Repeat it in its array.
    Repeat(Index),
}

pub fn json_mutation() -> impl Strategy<Value = JsonMutation> {
    prop_oneof![
        4 => (any::<Index>(), proptest::sample::select(HOSTILE_NUMBERS))
            .prop_map(|(i, t)| JsonMutation::Replace(i, t)),
        1 => any::<Index>().prop_map(JsonMutation::Drop),
        1 => any::<Index>().prop_map(JsonMutation::Repeat),
    ]
}

/// Byte ranges of the number tokens of a JSON text (outside strings).
pub fn number_tokens(text: &[u8]) -> Vec<(usize, usize)> {
    let (mut out, mut i, mut in_string) = (Vec::new(), 0, false);
    while i < text.len() {
        let c = text[i];
        if in_string {
            match c {
                b'\\' => i += 1,
                b'"' => in_string = false,
                _ => {}
            }
            i += 1;
        } else if c == b'"' {
            in_string = true;
            i += 1;
        } else if c == b'-' || c.is_ascii_digit() {
            let start = i;
            while i < text.len()
                && matches!(text[i], b'0'..=b'9' | b'-' | b'+' | b'.' | b'e' | b'E')
            {
                i += 1;
            }
            out.push((start, i));
        } else {
            i += 1;
        }
    }
    out
}

pub fn apply_json(text: &mut Vec<u8>, m: &JsonMutation) {
    let tokens = number_tokens(text);
    if tokens.is_empty() {
        return;
    }
    let pick = |i: &Index| tokens[i.index(tokens.len())];
    match m {
        JsonMutation::Replace(i, with) => {
            let (a, b) = pick(i);
            text.splice(a..b, with.bytes());
        }
        JsonMutation::Drop(i) => {
            let (a, b) = pick(i);
            if a > 0 && text[a - 1] == b',' {
                text.drain(a - 1..b);
            } else if text.get(b) == Some(&b',') {
                text.drain(a..=b);
            } else {
                text.drain(a..b);
            }
        }
        JsonMutation::Repeat(i) => {
            let (a, b) = pick(i);
            let mut copy = vec![b','];
            copy.extend_from_slice(&text[a..b]);
            text.splice(b..b, copy);
        }
    }
}

/// Byte-level or JSON-level changes to a JSON file.
#[derive(Clone, Debug)]
pub enum AnyMutation {
    Bytes(Mutation),
    Json(JsonMutation),
}

pub fn json_file_mutations() -> impl Strategy<Value = Vec<AnyMutation>> {
    proptest::collection::vec(
        prop_oneof![
            1 => mutation().prop_map(AnyMutation::Bytes),
            2 => json_mutation().prop_map(AnyMutation::Json),
        ],
        1..6,
    )
}

pub fn apply_all(bytes: &[u8], mutations: &[AnyMutation]) -> Vec<u8> {
    let mut out = bytes.to_vec();
    for m in mutations {
        match m {
            AnyMutation::Bytes(m) => apply(&mut out, m),
            AnyMutation::Json(m) => apply_json(&mut out, m),
        }
    }
    out
}

/// Whether every number of `json` is 0 or of magnitude 1e-10 to 1e10, the values under the
/// keys in `skip` aside (counters, a generator's state): damage that leaves a file's numbers
/// so must leave what is computed from them finite.
pub fn moderate(json: &serde_json::Value, skip: &[&str]) -> bool {
    match json {
        serde_json::Value::Number(n) => n
            .as_f64()
            .is_some_and(|x| x == 0.0 || (1e-10..=1e10).contains(&x.abs())),
        serde_json::Value::Array(items) => items.iter().all(|v| moderate(v, skip)),
        serde_json::Value::Object(fields) => fields
            .iter()
            .filter(|(k, _)| !skip.contains(&k.as_str()))
            .all(|(_, v)| moderate(v, skip)),
        _ => true,
    }
}
