//! A `FrontEnd` run over a sequence keeps its buffers: after the first frames, a frame of
//! the same size allocates a small part of what `front_end` allocates for it alone (the
//! result handed back and the salient regions' small maps; not the pyramids and maps).
//!
//! The bytes are counted by a global allocator that wraps the system one, per thread, so the
//! other tests of this binary running beside it do not count.
#![allow(unsafe_code)] // the counting allocator forwards to `System`

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;

use beobot_vision::frontend::{FrontEnd, FrontEndParams, front_end};

thread_local! {
    static BYTES: Cell<usize> = const { Cell::new(0) };
}

fn count(n: usize) {
    let _ = BYTES.try_with(|b| b.set(b.get() + n));
}

struct Counting;

// SAFETY: every call is forwarded unchanged to `System`; the counter is a const-initialised
// thread-local without a destructor, so touching it neither allocates nor re-enters.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count(layout.size());
        // SAFETY: as the caller's contract.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count(layout.size());
        // SAFETY: as the caller's contract.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as the caller's contract.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count(new_size);
        // SAFETY: as the caller's contract.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn bytes_of<T>(f: impl FnOnce() -> T) -> (usize, T) {
    let before = BYTES.with(Cell::get);
    let out = f();
    (BYTES.with(Cell::get) - before, out)
}

#[test]
fn a_reused_front_end_allocates_a_tenth_of_a_fresh_one() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../testdata/saliency/stimuli/i05june05_static_street_boston_p1010764.jpg");
    let img = image::open(path).expect("fixture").to_rgb8();
    let frame = image::imageops::resize(&img, 160, 120, image::imageops::FilterType::Triangle);
    let params = FrontEndParams::default();
    let (fresh, want) = bytes_of(|| front_end(&frame, &params).unwrap());
    let mut fe = FrontEnd::new(params);
    let (first, _) = bytes_of(|| fe.run(&frame).unwrap());
    fe.run(&frame).unwrap();
    let (later, got) = bytes_of(|| fe.run(&frame).unwrap());
    assert_eq!(got, want);
    println!("fresh {fresh} B, first reused {first} B, later {later} B per frame");
    // The fresh frame is about 3 MB; the first run of a `FrontEnd` as much.
    assert!(fresh > 2_000_000 && first > 2_000_000, "{fresh} {first}");
    assert!(later * 10 < fresh, "{later} of {fresh}");
}
