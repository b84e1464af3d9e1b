//! Float buffers lent out and taken back, so that a loop over frames of one size reuses the
//! previous frame's maps instead of allocating them afresh; and the small tables that
//! depend only on a parameter and a size (the oriented pyramid's carrier phases), kept
//! instead of computed again.
//!
//! Why it matters: a 160x120 frame of the saliency front end allocates about 4 MB of maps
//! (2.6 MB live at the peak). Freed at the end of the frame, that memory sits on top of the
//! heap, and glibc's allocator hands it back to the kernel (its trim threshold is 128 KiB),
//! so the next frame faults every page in again: about 250 page faults and a third of the
//! frame's time. Keeping the buffers keeps the pages.

use crate::pyramid::FloatImage;

/// Buffers sorted by exact capacity. A size's buffers never outnumber those lent out of it,
/// so buffers the pool never lent (made elsewhere and handed in) do not pile up.
#[derive(Default)]
pub(crate) struct Pool {
    bins: Vec<Bin>,
    /// Small tables that depend on a parameter and a length only (the oriented pyramid's
    /// carrier phases, a sine and cosine per sample), kept across frames.
    tables: Vec<(TableKey, Vec<(f32, f32)>)>,
}

/// A table's parameter (as bits) and length.
pub(crate) type TableKey = (u32, usize);

/// Tables kept at most; past this the oldest go (a caller cycling through many sizes).
const MAX_TABLES: usize = 256;

/// Sizes and bytes only: the buffers' contents are stale.
impl std::fmt::Debug for Pool {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pool")
            .field("sizes", &self.bins.len())
            .field("held_bytes", &self.held_bytes())
            .finish()
    }
}

struct Bin {
    cap: usize,
    free: Vec<Vec<f32>>,
    lent: usize,
}

impl Pool {
    fn bin(&mut self, cap: usize) -> &mut Bin {
        let i = match self.bins.iter().position(|b| b.cap == cap) {
            Some(i) => i,
            None => {
                self.bins.push(Bin {
                    cap,
                    free: Vec::new(),
                    lent: 0,
                });
                self.bins.len() - 1
            }
        };
        &mut self.bins[i]
    }

    /// A free buffer of capacity `cap`, if any, counted as lent either way.
    fn lend(&mut self, cap: usize) -> Option<Vec<f32>> {
        let b = self.bin(cap);
        b.lent += 1;
        b.free.pop()
    }

    /// An empty buffer of capacity `cap` (`Vec::with_capacity` when none is free).
    pub(crate) fn empty(&mut self, cap: usize) -> Vec<f32> {
        if cap == 0 {
            return Vec::new();
        }
        match self.lend(cap) {
            Some(mut v) => {
                v.clear();
                v
            }
            None => Vec::with_capacity(cap),
        }
    }

    /// `len` zeros.
    pub(crate) fn zeroed(&mut self, len: usize) -> Vec<f32> {
        let mut v = self.empty(len);
        v.resize(len, 0.0);
        v
    }

    /// `len` values for a caller that overwrites every one: a lent buffer keeps what its
    /// last user left (any values, never uninitialised memory), so it is not zeroed again.
    pub(crate) fn overwritten(&mut self, len: usize) -> Vec<f32> {
        if len == 0 {
            return Vec::new();
        }
        match self.lend(len) {
            Some(mut v) => {
                v.truncate(len);
                v.resize(len, 0.0);
                v
            }
            None => vec![0.0; len],
        }
    }

    /// A copy of `src`.
    pub(crate) fn copy_of(&mut self, src: &[f32]) -> Vec<f32> {
        let mut v = self.empty(src.len());
        v.extend_from_slice(src);
        v
    }

    /// Takes `v` back (dropped when its size has no buffer lent out).
    pub(crate) fn give(&mut self, v: Vec<f32>) {
        let cap = v.capacity();
        if let Some(b) = self.bins.iter_mut().find(|b| b.cap == cap)
            && b.lent > 0
        {
            b.lent -= 1;
            b.free.push(v);
        }
    }

    pub(crate) fn give_image(&mut self, m: FloatImage) {
        self.give(m.into_raw());
    }

    pub(crate) fn give_images(&mut self, ms: impl IntoIterator<Item = FloatImage>) {
        for m in ms {
            self.give_image(m);
        }
    }

    /// The table for `key`, taken out of the pool (hand it back with [`Pool::give_table`]),
    /// or `make()` if none is held.
    pub(crate) fn take_table(
        &mut self,
        key: TableKey,
        make: impl FnOnce() -> Vec<(f32, f32)>,
    ) -> Vec<(f32, f32)> {
        match self.tables.iter().position(|(k, _)| *k == key) {
            Some(i) => self.tables.swap_remove(i).1,
            None => make(),
        }
    }

    /// Keeps `table` for the next [`Pool::take_table`] of `key`.
    pub(crate) fn give_table(&mut self, key: TableKey, table: Vec<(f32, f32)>) {
        if self.tables.len() >= MAX_TABLES {
            self.tables.remove(0);
        }
        self.tables.push((key, table));
    }

    /// Drops every buffer and table held.
    pub(crate) fn clear(&mut self) {
        self.bins.clear();
        self.tables.clear();
    }

    /// Bytes held (free buffers and tables).
    pub(crate) fn held_bytes(&self) -> usize {
        let buffers: usize = self
            .bins
            .iter()
            .map(|b| b.free.len() * b.cap * std::mem::size_of::<f32>())
            .sum();
        let tables: usize = self
            .tables
            .iter()
            .map(|(_, t)| t.capacity() * std::mem::size_of::<(f32, f32)>())
            .sum();
        buffers + tables
    }

    /// Free buffers held.
    #[cfg(test)]
    pub(crate) fn held(&self) -> usize {
        self.bins.iter().map(|b| b.free.len()).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_come_back_by_key_and_stay_bounded() {
        let mut p = Pool::default();
        let mut made = 0;
        let mut make = |v: f32| {
            made += 1;
            vec![(v, v); 3]
        };
        let t = p.take_table((1, 3), || make(1.0));
        p.give_table((1, 3), t);
        // Held: the same table comes back without being made again; another key is made.
        assert_eq!(p.take_table((1, 3), || make(9.0)), vec![(1.0, 1.0); 3]);
        assert_eq!(p.take_table((2, 3), || make(2.0)), vec![(2.0, 2.0); 3]);
        assert_eq!(made, 2);
        for i in 0..2 * MAX_TABLES {
            p.give_table((i as u32, 1), vec![(0.0, 0.0)]);
        }
        assert_eq!(p.tables.len(), MAX_TABLES);
        assert_eq!(p.held_bytes(), MAX_TABLES * 8);
        p.clear();
        assert_eq!(p.held_bytes(), 0);
    }

    #[test]
    fn lends_back_what_it_was_given_and_drops_strangers() {
        let mut p = Pool::default();
        let a = p.zeroed(100);
        assert_eq!((a.len(), a.capacity()), (100, 100));
        let ptr = a.as_ptr();
        p.give(a);
        assert_eq!(p.held(), 1);
        assert_eq!(p.held_bytes(), 400);
        // The same buffer comes back, emptied.
        let b = p.empty(100);
        assert_eq!((b.len(), b.as_ptr()), (0, ptr));
        // A buffer the pool never lent is dropped: nothing of its size is out...
        p.give(vec![1.0; 50]);
        assert_eq!(p.held(), 0);
        // ...and of a size that is out, it stands in for the one lent.
        p.give(vec![1.0; 100]);
        assert_eq!(p.held(), 1);
        drop(b);
        p.give(vec![2.0; 100]);
        assert_eq!(p.held(), 1);
        assert!(p.zeroed(100).iter().all(|&v| v == 0.0));
        // `overwritten` hands back what was left in the buffer, at the length asked for.
        let mut c = p.zeroed(100);
        c.fill(7.0);
        p.give(c);
        let d = p.overwritten(100);
        assert_eq!((d.len(), d[99]), (100, 7.0));
        p.give(d);
        assert_eq!(p.overwritten(100).capacity(), 100);
        assert_eq!(p.overwritten(30).len(), 30);
        assert_eq!(p.empty(0).capacity(), 0);
        p.clear();
        assert_eq!(p.held_bytes(), 0);
    }
}
