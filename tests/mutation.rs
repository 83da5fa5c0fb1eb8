//! Structure-aware mutation of text inputs, shared by every reader's
//! mutation test (issue 18): truncations, byte flips, extreme numbers
//! (NaN, ±inf, ±1e308, huge integers, subnormals), deleted and duplicated
//! lines, values of the wrong type. Deterministic for a given seed.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Inputs per reader in the mutation tests.
pub const INPUTS: usize = 1200;

/// The longest one reader call may take before the test calls it a hang.
pub const HANG: Duration = Duration::from_secs(20);

/// Values a number (or a token) is replaced by.
pub const EXTREMES: [&str; 10] = ["NaN", "inf", "-inf", "1e308", "-1e308", "99999999999999999999", "-0", "1e-320", "\"text\"", "[]"];

/// One mutation of `text`.
pub fn mutate(text: &str, rng: &mut ChaCha8Rng) -> String {
    let lines: Vec<&str> = text.lines().collect();
    match rng.random_range(0..6) {
        0 => {
            let cut = rng.random_range(0..text.len());
            let mut cut = cut;
            while !text.is_char_boundary(cut) {
                cut -= 1;
            }
            text[..cut].to_owned()
        }
        1 => {
            let mut b = text.as_bytes().to_vec();
            let i = rng.random_range(0..b.len());
            b[i] ^= 1 << rng.random_range(0..7);
            String::from_utf8_lossy(&b).into_owned()
        }
        2 => {
            // Replace one number (or bare token after ':') by an extreme value.
            let starts: Vec<usize> = text.char_indices().filter(|(i, c)| (c.is_ascii_digit() || *c == '-') && !text[..*i].ends_with(|p: char| p.is_ascii_alphanumeric() || p == '.' || p == '_' || p == '-')).map(|(i, _)| i).collect();
            if starts.is_empty() {
                return text.to_owned();
            }
            let s = starts[rng.random_range(0..starts.len())];
            let e = text[s + 1..].find(|c: char| !(c.is_ascii_alphanumeric() || c == '.' || c == '-' || c == '+')).map_or(text.len(), |k| s + 1 + k);
            format!("{}{}{}", &text[..s], EXTREMES[rng.random_range(0..EXTREMES.len())], &text[e..])
        }
        3 if lines.len() > 1 => {
            let k = rng.random_range(0..lines.len());
            lines.iter().enumerate().filter(|(i, _)| *i != k).map(|(_, l)| *l).collect::<Vec<_>>().join("\n")
        }
        4 if !lines.is_empty() => {
            let k = rng.random_range(0..lines.len());
            let mut v = lines.clone();
            v.insert(k, lines[k]);
            v.join("\n") + "\n"
        }
        _ => {
            // A string value becomes a number, or a number a string.
            match text.find('"') {
                Some(i) if rng.random_bool(0.5) => {
                    let j = text[i + 1..].find('"').map_or(text.len(), |k| i + 2 + k);
                    format!("{}42{}", &text[..i], &text[j.min(text.len())..])
                }
                _ => text.replacen(|c: char| c.is_ascii_digit(), "\"7\"", 1),
            }
        }
    }
}

/// `count` mutants of `originals` (taken in turn), one to three mutations
/// each, from `seed`.
pub fn mutants(originals: &[String], seed: u64, count: usize) -> Vec<String> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|k| {
            let mut text = originals[k % originals.len()].clone();
            for _ in 0..rng.random_range(1..=3) {
                if !text.is_empty() {
                    text = mutate(&text, &mut rng);
                }
            }
            text
        })
        .collect()
}

/// Byte-level mutants of a binary file (truncations, flipped and random
/// bytes, deleted and duplicated runs), from `seed`.
pub fn byte_mutants(original: &[u8], seed: u64, count: usize) -> Vec<Vec<u8>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let mut b = original.to_vec();
            for _ in 0..rng.random_range(1..=4) {
                if b.is_empty() {
                    break;
                }
                let i = rng.random_range(0..b.len());
                match rng.random_range(0..5) {
                    0 => b.truncate(i),
                    1 => b[i] ^= 1 << rng.random_range(0..8),
                    2 => b[i] = rng.random_range(0..=255u8),
                    3 => {
                        let j = (i + rng.random_range(1..64)).min(b.len());
                        b.drain(i..j);
                    }
                    _ => {
                        let j = (i + rng.random_range(1..64)).min(b.len());
                        let run = b[i..j].to_vec();
                        b.splice(i..i, run);
                    }
                }
            }
            b
        })
        .collect()
}

/// Runs `read` on input `k`, failing the test with the input when it
/// panics or takes longer than [`HANG`].
pub fn guarded<T>(what: &str, k: usize, input: &str, read: impl FnOnce() -> T) -> T {
    if let Some(dir) = std::env::var_os("RPAR_MUTATION_TRACE") {
        // Debugging a hang: the input about to be read, in a file.
        let _ = std::fs::write(std::path::Path::new(&dir).join("current-input"), input);
        eprintln!("{what}: input {k}");
    }
    let t0 = Instant::now();
    let out = catch_unwind(AssertUnwindSafe(read)).unwrap_or_else(|_| panic!("{what}: input {k} panicked:\n{input}"));
    assert!(t0.elapsed() < HANG, "{what}: input {k} took {:?}:\n{input}", t0.elapsed());
    out
}
