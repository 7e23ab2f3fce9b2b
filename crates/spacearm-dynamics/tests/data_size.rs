//! Issue 6 item 1: the memory a `Data` holds for the satellite of docs/theory.md §4.6 (`sat7.urdf`, 1000 kg
//! base + 7-DOF arm): `size_of::<Data>()` plus the heap bytes live after `model.data()`, counted
//! by a global allocator. Target ≤ 32 KiB. `cargo test -p spacearm-dynamics --test data_size -- --nocapture`
//! prints the numbers.

use spacearm_dynamics::{Data, ModelData};
use spacearm_model::Base;
use spacearm_testutil::{CountingAllocator, heap_bytes_of, sat7};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn satellite_data_fits_in_32_kib() {
    for base in [Base::Fixed, Base::Floating] {
        let model = sat7(base);
        let (data, heap) = heap_bytes_of(|| model.data());
        let stack = std::mem::size_of::<Data>() as isize;
        let total = stack + heap;
        println!("sat7 {base:?}: size_of::<Data>() = {stack} B, heap = {heap} B, total = {total} B ({:.1} KiB)", total as f64 / 1024.0);
        assert!(heap > 0, "the counter saw no allocation: the measurement is broken");
        assert!(total <= 32 * 1024, "Data for sat7 ({base:?}) holds {total} B > 32 KiB");
        // A clone holds the same amount: nothing is shared or lazily grown.
        let (_copy, heap2) = heap_bytes_of(|| data.clone());
        assert_eq!(heap2, heap, "a clone of Data holds a different heap size");
    }
}

/// Issue 13 item 3: `Data::new` is linear in the number of joints; the dense `nv × nv` buffers
/// (mass matrix, `H*` and their factors) are allocated when an algorithm needing them first runs.
/// Before, 12,000 links took ~4.6 GB at construction.
#[test]
fn data_holds_no_dense_buffer_until_an_algorithm_needs_one() {
    let n = 1500;
    let model = spacearm_testutil::random_tree(7, n, Base::Floating);
    let nv = model.nv();
    let dense = 8 * nv * nv; // one nv × nv f64 buffer
    let (_, heap) = heap_bytes_of(|| model.data());
    println!("{n} joints: Data::new holds {heap} B; one dense buffer is {dense} B");
    assert!(heap > 0, "the counter saw no allocation: the measurement is broken");
    assert!((heap as usize) < dense / 2, "Data::new holds {heap} B, as much as a dense {nv} x {nv} buffer ({dense} B)");
    let (_, after) = heap_bytes_of(|| {
        let mut data = model.data();
        spacearm_dynamics::crba(&model, &mut data, &vec![0.1; model.nq()]).unwrap();
        data
    });
    assert!((after - heap) as usize >= dense, "crba must hold its mass matrix: {after} B vs {heap} B before");
}
