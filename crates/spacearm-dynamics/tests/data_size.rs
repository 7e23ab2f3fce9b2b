//! Issue 6 item 1: the memory a `Data` holds for the satellite of docs/theory.md §4.6 (`sat7.urdf`, 1000 kg
//! base + 7-DOF arm): `size_of::<Data>()` plus the heap bytes live after `model.data()`, counted
//! by a global allocator. Target ≤ 32 KiB. `cargo test -p spacearm-dynamics --test data_size -- --nocapture`
//! prints the numbers.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicIsize, Ordering};

use spacearm_dynamics::{Data, ModelData};
use spacearm_model::{Base, Model};

struct CountingAlloc;
static LIVE_BYTES: AtomicIsize = AtomicIsize::new(0);
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LIVE_BYTES.fetch_add(layout.size() as isize, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE_BYTES.fetch_sub(layout.size() as isize, Ordering::SeqCst);
        unsafe { System.dealloc(ptr, layout) }
    }
}
#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

const SAT7: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/models/sat7.urdf");

/// Heap bytes still held after `make` returns, and what it made.
fn heap_bytes_of<T>(make: impl FnOnce() -> T) -> (T, isize) {
    let before = LIVE_BYTES.load(Ordering::SeqCst);
    let value = make();
    (value, LIVE_BYTES.load(Ordering::SeqCst) - before)
}

#[test]
fn satellite_data_fits_in_32_kib() {
    for base in [Base::Fixed, Base::Floating] {
        let model = Model::from_urdf_file(SAT7, base).unwrap();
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
