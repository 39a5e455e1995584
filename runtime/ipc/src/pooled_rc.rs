//! [`PooledRc`]: the shared-state pointer of [`crate::PrivateIpc`]'s ports and samples
//! (`ArcThreadSafetyPolicy`), a single-threaded reference count like iceoryx2's own
//! `SingleThreaded` (an `Rc`), whose memory blocks are kept for reuse instead of freed.
//!
//! # Why
//!
//! iceoryx2 0.10 makes a fresh shared state for every sample it loans
//! (`SampleMutUninit::new` → `ChunkMutSharedState::new` → `ArcThreadSafetyPolicy::new`): with
//! `SingleThreaded` that is an `Rc::new` of 48 bytes per publish, freed once the sample is sent.
//! The service variant chooses the policy, and [`crate::PrivateIpc`] is ours, so this policy
//! takes the freed block back on a per-thread free list of its size class and hands it out again
//! at the next `new`: after a loop's first publish, a publish allocates nothing
//! (`tests/publish_alloc.rs` counts it), with no change to iceoryx2's code.
//!
//! # How
//!
//! A block holds the count and the value. Blocks of up to [`MAX_POOLED_BYTES`] with an alignment
//! of at most [`CLASS_BYTES`] are pooled in size classes of [`CLASS_BYTES`]; at most
//! [`MAX_FREE_PER_CLASS`] free blocks are kept per class and thread (what a loop needs is one or
//! two), the rest are freed; larger or more aligned values are allocated and freed as usual. The
//! type is neither `Send` nor `Sync` (as `SingleThreaded`), so a block is always freed on the
//! thread that made it and the lists need no lock. The free lists have no destructor: a thread
//! that ends leaves its few free blocks behind (at most a few KiB).

use iceoryx2_bb_elementary_traits::testing::abandonable::Abandonable;
use iceoryx2_cal::arc_sync_policy::{ArcSyncPolicy, ArcSyncPolicyCreationError, LockGuard};
use std::alloc::Layout;
use std::cell::Cell;
use std::fmt::Debug;
use std::marker::PhantomData;
use std::ops::Deref;
use std::ptr::{self, NonNull};

/// The granularity (and the largest alignment) of the pooled blocks, bytes.
pub const CLASS_BYTES: usize = 16;

/// The largest block pooled, bytes (count included).
pub const MAX_POOLED_BYTES: usize = 1024;

/// Free blocks kept per size class and thread.
pub const MAX_FREE_PER_CLASS: u32 = 32;

const CLASSES: usize = MAX_POOLED_BYTES / CLASS_BYTES;

thread_local! {
    /// Per size class: the head of the free list (each free block's first word points to the
    /// next) and its length. No destructor, so it is usable until the thread is gone.
    static FREE: [Cell<(*mut u8, u32)>; CLASSES] =
        const { [const { Cell::new((ptr::null_mut(), 0)) }; CLASSES] };
}

/// The size class of `layout` and the layout its blocks are allocated with, if it is pooled.
fn class_of(layout: Layout) -> Option<(usize, Layout)> {
    if layout.align() > CLASS_BYTES || layout.size() > MAX_POOLED_BYTES || layout.size() == 0 {
        return None;
    }
    let class = layout.size().div_ceil(CLASS_BYTES) - 1;
    let block = Layout::from_size_align((class + 1) * CLASS_BYTES, CLASS_BYTES).ok()?;
    Some((class, block))
}

/// A block for `layout`: a pooled one when the thread has one free, else a new one.
fn take(layout: Layout) -> Option<NonNull<u8>> {
    let Some((class, block)) = class_of(layout) else {
        // SAFETY: `layout` has a non-zero size (the count is in every block).
        return NonNull::new(unsafe { std::alloc::alloc(layout) });
    };
    let reused = FREE
        .try_with(|free| {
            let (head, len) = free[class].get();
            let head = NonNull::new(head)?;
            // SAFETY: a free block's first word holds the next free block (written by `give`);
            // blocks are CLASS_BYTES-aligned and at least that big.
            let next = unsafe { head.cast::<*mut u8>().as_ptr().read() };
            free[class].set((next, len - 1));
            Some(head)
        })
        .ok()
        .flatten();
    // SAFETY: `block` has a non-zero size.
    reused.or_else(|| NonNull::new(unsafe { std::alloc::alloc(block) }))
}

/// Gives back a block taken for `layout`: onto the thread's free list while it is short, else to
/// the allocator.
///
/// # Safety
/// `block` came from [`take`] with the same `layout` and its value has been dropped.
unsafe fn give(block: NonNull<u8>, layout: Layout) {
    let Some((class, pooled)) = class_of(layout) else {
        // SAFETY: allocated by `take` with this layout.
        unsafe { std::alloc::dealloc(block.as_ptr(), layout) };
        return;
    };
    let kept = FREE
        .try_with(|free| {
            let (head, len) = free[class].get();
            if len >= MAX_FREE_PER_CLASS {
                return false;
            }
            // SAFETY: the block is ours, CLASS_BYTES-aligned and at least a pointer big.
            unsafe { block.cast::<*mut u8>().as_ptr().write(head) };
            free[class].set((block.as_ptr(), len + 1));
            true
        })
        .unwrap_or(false);
    if !kept {
        // SAFETY: allocated by `take` with the class's layout.
        unsafe { std::alloc::dealloc(block.as_ptr(), pooled) };
    }
}

/// The count and the value, in one block.
struct Inner<T> {
    strong: Cell<usize>,
    value: T,
}

/// A single-threaded reference-counted `T` in a pooled block (see the module documentation).
pub struct PooledRc<T: Send + Debug + Abandonable> {
    inner: NonNull<Inner<T>>,
    _owns: PhantomData<Inner<T>>,
}

impl<T: Send + Debug + Abandonable> PooledRc<T> {
    fn inner(&self) -> &Inner<T> {
        // SAFETY: the block lives while any PooledRc points to it.
        unsafe { self.inner.as_ref() }
    }
}

impl<T: Send + Debug + Abandonable> Debug for PooledRc<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PooledRc")
            .field("data", &self.inner().value)
            .finish()
    }
}

impl<T: Send + Debug + Abandonable> Clone for PooledRc<T> {
    fn clone(&self) -> Self {
        let strong = &self.inner().strong;
        strong.set(strong.get() + 1);
        Self {
            inner: self.inner,
            _owns: PhantomData,
        }
    }
}

impl<T: Send + Debug + Abandonable> Drop for PooledRc<T> {
    fn drop(&mut self) {
        let strong = &self.inner().strong;
        let left = strong.get() - 1;
        strong.set(left);
        if left == 0 {
            // SAFETY: the last reference: nobody else can reach the value or the block.
            unsafe {
                ptr::drop_in_place(&raw mut (*self.inner.as_ptr()).value);
                give(self.inner.cast(), Layout::new::<Inner<T>>());
            }
        }
    }
}

impl<T: Send + Debug + Abandonable> Abandonable for PooledRc<T> {
    /// As iceoryx2's `SingleThreaded`: the last reference abandons the value in place (and the
    /// block is left as it is); another one only gives up its count.
    unsafe fn abandon_in_place(this: NonNull<Self>) {
        // SAFETY: the caller hands over a valid PooledRc that is not used again.
        let inner = unsafe { this.as_ref() }.inner;
        // SAFETY: the block lives while `this` points to it.
        if unsafe { inner.as_ref() }.strong.get() == 1 {
            // SAFETY: the only reference, so the value is ours to abandon.
            unsafe {
                T::abandon_in_place(NonNull::new_unchecked(&raw mut (*inner.as_ptr()).value))
            };
        } else {
            // SAFETY: another reference keeps the block alive; this one is given up.
            unsafe { ptr::drop_in_place(this.as_ptr()) };
        }
    }
}

/// Access to a [`PooledRc`]'s value while the policy object is borrowed.
#[derive(Debug)]
pub struct PooledGuard<'parent, T> {
    value: &'parent T,
}

impl<T> Deref for PooledGuard<'_, T> {
    type Target = T;

    fn deref(&self) -> &T {
        self.value
    }
}

impl<'parent, T: Send + Debug + Abandonable> LockGuard<'parent, T> for PooledGuard<'parent, T> {}

impl<T: Send + Debug + Abandonable> ArcSyncPolicy<T> for PooledRc<T> {
    type LockGuard<'parent>
        = PooledGuard<'parent, T>
    where
        Self: 'parent,
        T: 'parent;

    fn new(value: T) -> Result<Self, ArcSyncPolicyCreationError> {
        let block = take(Layout::new::<Inner<T>>())
            .ok_or(ArcSyncPolicyCreationError::InsufficientResources)?
            .cast::<Inner<T>>();
        // SAFETY: a fresh (or given back) block big and aligned enough for Inner<T>.
        unsafe {
            block.as_ptr().write(Inner {
                strong: Cell::new(1),
                value,
            });
        }
        Ok(Self {
            inner: block,
            _owns: PhantomData,
        })
    }

    fn lock(&self) -> Self::LockGuard<'_> {
        PooledGuard {
            value: &self.inner().value,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::rc::Rc;

    /// Counts its drops.
    #[derive(Debug)]
    struct Probe(Rc<Cell<u32>>, [u64; 4]);

    // SAFETY (test only): the probes never cross threads.
    unsafe impl Send for Probe {}

    impl Abandonable for Probe {
        unsafe fn abandon_in_place(_: NonNull<Self>) {}
    }

    impl Drop for Probe {
        fn drop(&mut self) {
            self.0.set(self.0.get() + 1);
        }
    }

    #[test]
    fn the_value_is_dropped_once_with_its_last_reference_and_its_block_reused() {
        let drops = Rc::new(Cell::new(0));
        let a = PooledRc::new(Probe(drops.clone(), [7; 4])).unwrap();
        let block = a.inner.cast::<u8>();
        let b = a.clone();
        assert_eq!(b.lock().1, [7; 4]);
        drop(a);
        assert_eq!(drops.get(), 0, "a reference is left");
        drop(b);
        assert_eq!(drops.get(), 1);
        let c = PooledRc::new(Probe(drops.clone(), [9; 4])).unwrap();
        assert_eq!(c.inner.cast::<u8>(), block, "the freed block came back");
        assert_eq!(c.lock().1, [9; 4]);
        drop(c);
        assert_eq!(drops.get(), 2);
    }

    #[test]
    fn size_classes_cover_small_blocks_and_leave_out_big_or_overaligned_ones() {
        let layout = |size, align| Layout::from_size_align(size, align).unwrap();
        assert_eq!(class_of(layout(48, 8)).map(|c| c.0), Some(2));
        assert_eq!(class_of(layout(49, 8)).map(|c| c.1.size()), Some(64));
        assert_eq!(class_of(layout(1, 1)).map(|c| c.0), Some(0));
        assert_eq!(
            class_of(layout(MAX_POOLED_BYTES, 16)).map(|c| c.0),
            Some(CLASSES - 1)
        );
        assert_eq!(class_of(layout(MAX_POOLED_BYTES + 1, 8)), None);
        assert_eq!(class_of(layout(64, 64)), None);
    }

    #[test]
    fn a_thread_keeps_at_most_its_share_of_free_blocks() {
        std::thread::spawn(|| {
            let drops = Rc::new(Cell::new(0));
            let many: Vec<_> = (0..MAX_FREE_PER_CLASS + 8)
                .map(|_| PooledRc::new(Probe(drops.clone(), [0; 4])).unwrap())
                .collect();
            drop(many);
            assert_eq!(drops.get(), MAX_FREE_PER_CLASS + 8);
            let (class, _) = class_of(Layout::new::<Inner<Probe>>()).unwrap();
            assert_eq!(FREE.with(|f| f[class].get().1), MAX_FREE_PER_CLASS);
        })
        .join()
        .unwrap();
    }
}
