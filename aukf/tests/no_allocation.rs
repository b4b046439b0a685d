//! A predict/update cycle allocates nothing after construction.

// A counting global allocator is the one way to watch allocations.
#![allow(unsafe_code)]
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use aukf::{
    Adaptation, Filter, FilterConfig, Gate, MeasurementModel, Method, ProcessModel, Sensor,
    SigmaParams,
};
use nalgebra::{SMatrix, SVector, Vector2};

struct Counting;

thread_local! {
    // Per thread: the test harness runs tests on parallel threads.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn the_counter_counts() {
    let before = allocations();
    let v = std::hint::black_box(vec![1u8; 64]);
    assert!(allocations() > before && v.len() == 64);
}

struct Cv;
impl ProcessModel<2, 2, 0> for Cv {
    fn propagate(&self, x: &Vector2<f64>, _u: &SVector<f64, 0>, dt: f64) -> Vector2<f64> {
        Vector2::new(x[0] + dt * x[1], x[1])
    }
}
struct Pos;
impl MeasurementModel<2, 2, 1, 1> for Pos {
    fn measure(&self, x: &Vector2<f64>) -> SVector<f64, 1> {
        SVector::from([x[0]])
    }
}

#[test]
fn predict_and_update_allocate_nothing() {
    for adaptation in [
        Adaptation::None,
        Adaptation::PaperMap,
        Adaptation::default(),
    ] {
        let config = FilterConfig {
            method: Method::Unscented(SigmaParams::default()),
            adaptation,
            process_noise: SMatrix::identity() * 1e-4,
        };
        let mut f = Filter::new(Cv, config, Vector2::zeros(), SMatrix::identity()).unwrap();
        let mut s = Sensor::new(Pos, SMatrix::identity() * 0.01, Gate::ChiSquare(0.999)).unwrap();
        let mut ahead = [Vector2::zeros(); 20];
        let before = allocations();
        for k in 0..300 {
            f.predict(&SVector::zeros(), 0.01).unwrap();
            f.update(&mut s, &SVector::from([0.003 * k as f64]))
                .unwrap();
            f.lookahead_mean(&SVector::zeros(), 0.01, &mut ahead)
                .unwrap();
        }
        assert_eq!(allocations() - before, 0, "{adaptation:?}");
    }
}
