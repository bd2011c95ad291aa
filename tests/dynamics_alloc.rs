//! Evaluation allocates nothing after `Data::new`: a counting global allocator around the hot
//! calls (evaluate, rnea, acceleration_energies, the generic RNEA on jets).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use hodyn::dynamics::{
    self, Data, EnergyWorkspace, ExternalWrench, JointDerivatives, Model, ModelConfig,
    acceleration_energies,
};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn evaluation_allocates_nothing() {
    let text = std::fs::read_to_string(format!(
        "{}/tests/fixtures/dynamics/arm7.urdf",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    // With an external wrench, so that branch of the RNEA runs too.
    let config = ModelConfig {
        external_wrench: Some(ExternalWrench {
            link: "tool".into(),
            force: [1.0, 2.0, 3.0],
            torque: [0.1, 0.2, 0.3],
        }),
        ..ModelConfig::default()
    };
    let model = Model::from_urdf_str(&text, &config).unwrap();
    let start = ALLOCATIONS.load(Ordering::SeqCst);
    let mut data = Data::new(&model);
    // The counter is live: making the workspace does allocate.
    assert!(ALLOCATIONS.load(Ordering::SeqCst) > start);
    let mut energy_ws = EnergyWorkspace::<5>::new(&model);
    let q = [0.1, -0.2, 0.3, 0.05, 0.5, -0.6, 0.7];
    let qd = [0.5; 7];
    let qdd = [-1.0; 7];
    let qddd = [2.0; 7];
    let qdddd = [-3.0; 7];
    let x = JointDerivatives {
        q: &q,
        qd: &qd,
        qdd: &qdd,
        qddd: &qddd,
        qdddd: &qdddd,
    };
    let derivatives: [&[f64]; 5] = [&q, &qd, &qdd, &qddd, &qdddd];

    let before = ALLOCATIONS.load(Ordering::SeqCst);
    let mut checksum = 0.0;
    for _ in 0..100 {
        let out = dynamics::evaluate(&model, &mut data, &x).unwrap();
        checksum += out.effort[0] + out.effort_second_derivative[6] + out.energy[3];
        checksum += dynamics::rnea(&model, &mut data, &q, &qd, &qdd).unwrap()[3];
        checksum += acceleration_energies(&model, &mut energy_ws, &derivatives, 3).unwrap();
        checksum += dynamics::effort_parts(&model, &mut data, &x)
            .unwrap()
            .external
            .effort[2];
    }
    // An error path must not allocate either (the error value is plain data).
    let short = JointDerivatives { q: &q[..6], ..x };
    let failed = dynamics::evaluate(&model, &mut data, &short).is_err();
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert!(checksum.is_finite());
    assert!(failed);
    assert_eq!(after - before, 0, "allocations during evaluation");
}
