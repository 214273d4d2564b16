//! Large fresh buffers (images, deformed point sets) that the kernel backs with transparent
//! huge pages.
//!
//! A fresh allocation of many megabytes is mapped lazily: each 4 KiB page is faulted in on
//! first write, about 1 µs a fault on the 2-core development machine — writing a new 48 MiB
//! image costs more in page faults (≈ 12 ms) than the warp that fills it. On Linux, a buffer
//! of at least 4 MiB is marked `MADV_HUGEPAGE` before anything touches it (as numpy marks its
//! arrays), so it faults in 2 MiB at a time where the system allows it (transparent huge
//! pages in `madvise` or `always` mode); elsewhere, or when the kernel declines, nothing
//! changes but the speed. Zeroed buffers stay lazily mapped (the allocator's zeroed memory),
//! so the threads that fill them fault their own pages in parallel.

/// Buffers at least this large (bytes) are advised.
const ADVISED: usize = 1 << 22;

/// `n` copies of `zero`, which should be all-zero bits (0, 0.0, arrays of them): the memory
/// is then the allocator's zeroed pages, not yet touched.
pub fn zeroed<T: Clone>(zero: T, n: usize) -> Vec<T> {
    let v = vec![zero; n];
    advise(&v);
    v
}

/// A copy of `src` in a new, advised buffer.
pub fn copy_of<T: Copy>(src: &[T]) -> Vec<T> {
    let mut v: Vec<T> = Vec::with_capacity(src.len());
    advise_spare(&mut v);
    v.extend_from_slice(src);
    v
}

/// Advises the pages of `v`'s elements (see the module docs).
fn advise<T>(v: &[T]) {
    advise_range(v.as_ptr() as usize, std::mem::size_of_val(v));
}

/// Advises the pages of `v`'s capacity.
fn advise_spare<T>(v: &mut Vec<T>) {
    advise_range(
        v.as_mut_ptr() as usize,
        v.capacity() * std::mem::size_of::<T>(),
    );
}

#[allow(unused_variables)]
fn advise_range(start: usize, bytes: usize) {
    #[cfg(target_os = "linux")]
    if bytes >= ADVISED {
        const PAGE: usize = 4096;
        let first = start.next_multiple_of(PAGE);
        let end = (start + bytes) / PAGE * PAGE;
        if end > first {
            // SAFETY: [first, end) lies within one live allocation (the caller's buffer);
            // madvise only advises the kernel about those pages and changes no memory
            // contents. Its result is ignored: the advice is optional.
            unsafe {
                libc::madvise(first as *mut libc::c_void, end - first, libc::MADV_HUGEPAGE);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buffers_hold_what_they_should() {
        for n in [0, 1, 1000, 3 << 20] {
            let z = zeroed(0u16, n);
            assert_eq!(z.len(), n);
            assert!(z.iter().all(|&v| v == 0));
            let src: Vec<[f32; 3]> = (0..n).map(|i| [i as f32, 1.0, -2.0]).collect();
            assert_eq!(copy_of(&src), src);
        }
        assert!(zeroed([0.0f64; 3], 5).iter().all(|p| *p == [0.0; 3]));
    }
}
