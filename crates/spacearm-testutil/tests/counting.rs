//! The counting allocator counts this thread's allocations and live bytes.

use spacearm_testutil::{CountingAllocator, allocations, count, heap_bytes_of};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn counts_allocations_and_live_bytes() {
    assert_eq!(count(|| assert_eq!(1 + 1, 2)), 0);
    assert_eq!(count(|| drop(std::hint::black_box(vec![0u8; 16]))), 1);
    assert_eq!(count(|| drop(std::hint::black_box(vec![0u64; 16]))), 1, "alloc_zeroed counts one");
    let grown = count(|| {
        let mut v: Vec<u8> = Vec::with_capacity(1);
        v.extend_from_slice(&[1; 100]);
        drop(std::hint::black_box(v));
    });
    assert_eq!(grown, 2, "alloc then realloc");
    let (v, bytes) = heap_bytes_of(|| vec![0u8; 1000]);
    assert_eq!(bytes, 1000);
    let (_, freed) = heap_bytes_of(|| drop(v));
    assert_eq!(freed, -1000);
    let before = allocations();
    let b = std::hint::black_box(Box::new(1u32));
    assert_eq!(allocations() - before, 1);
    drop(b);
}
