//! Shared helpers of the dynamics integration tests.
#![allow(dead_code)]

use hodyn::dynamics::{Model, ModelConfig};

/// Path of a file in the repository.
pub fn repo_path(relative: &str) -> String {
    format!("{}/{relative}", env!("CARGO_MANIFEST_DIR"))
}

/// Load a URDF of the repository into a model.
pub fn load(relative: &str, config: &ModelConfig) -> Model {
    let text = std::fs::read_to_string(repo_path(relative)).expect("read URDF");
    Model::from_urdf_str(&text, config).expect("build model")
}

/// A small deterministic generator (xorshift64*) so failures reproduce.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed.max(1))
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (x >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    pub fn vec(&mut self, n: usize, lo: f64, hi: f64) -> Vec<f64> {
        (0..n).map(|_| self.range(lo, hi)).collect()
    }
}

/// `|got − want| ≤ tol · max(|want|, 1)`: relative, absolute near zero.
pub fn assert_close(got: f64, want: f64, tol: f64, what: &str) {
    let err = (got - want).abs();
    assert!(
        err <= tol * want.abs().max(1.0),
        "{what}: got {got:e}, want {want:e}, error {err:e} > {tol:e}·max(|want|,1)"
    );
}
