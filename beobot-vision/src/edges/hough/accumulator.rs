//! The accumulator of the probabilistic Hough transform: per-angle fixed-point tables, the
//! cell types and the two index forms the vote loop runs on.

/// Per-angle constants of the accumulator: 16.16 fixed-point `cos/rho`, `sin/rho`, and the
/// offset of the angle's row, laid out compactly (each row spans only the rho range the image
/// can reach at that angle).
#[derive(Clone)]
pub(super) struct AngleTable {
    pub(super) trig: Vec<f32>,
    cos_fx: Vec<i32>,
    sin_fx: Vec<i32>,
    pub(super) base: Vec<i32>,
    pub(super) cells: usize,
}

impl AngleTable {
    pub(super) fn new(numangle: usize, theta: f32, irho: f32, w: i32, h: i32) -> Self {
        let mut t = Self {
            trig: Vec::with_capacity(numangle * 2),
            cos_fx: Vec::with_capacity(numangle),
            sin_fx: Vec::with_capacity(numangle),
            base: Vec::with_capacity(numangle),
            cells: 0,
        };
        for n in 0..numangle {
            let a = n as f32 * theta;
            let (c, s) = (a.cos() * irho, a.sin() * irho);
            t.trig.extend([c, s]);
            let (cf, sf) = ((c * 65536.0).round() as i32, (s * 65536.0).round() as i32);
            // The index is monotone in x and y, so its extremes lie at the image corners.
            let (mut lo, mut hi) = (i32::MAX, i32::MIN);
            for (x, y) in [(0, 0), (w - 1, 0), (0, h - 1), (w - 1, h - 1)] {
                let r = (x * cf + y * sf + 32768) >> 16;
                lo = lo.min(r);
                hi = hi.max(r);
            }
            t.cos_fx.push(cf);
            t.sin_fx.push(sf);
            t.base.push(t.cells as i32 - lo);
            t.cells += (hi - lo + 1) as usize;
        }
        t
    }

    /// Accumulator index of pixel (x, y) for every angle (the reference for
    /// [`ProductTable::indices`]).
    #[cfg(test)]
    pub(super) fn indices(&self, x: i32, y: i32, out: &mut [u32]) {
        for (o, ((&c, &s), &b)) in out
            .iter_mut()
            .zip(self.cos_fx.iter().zip(&self.sin_fx).zip(&self.base))
        {
            *o = (((x * c + y * s + 32768) >> 16) + b) as u32;
        }
    }
}

/// x·cos and y·sin + ½ of every angle, tabulated per column and row: the voting loop then
/// needs no multiplies (baseline x86-64 has no packed 32-bit multiply).
///
/// When the accumulator has at most 2^16 cells (320×240 at 1° has 64,132), each angle's row
/// offset is folded into the x table as `base · 2^16`: the true sum `x·cos + y·sin + ½ +
/// base · 2^16` then lies in `[0, 2^32)`, so wrapping u32 arithmetic gives it exactly and
/// one logical shift yields the index (no per-angle offset to load and add).
#[derive(Clone)]
pub(super) struct ProductTable {
    na: usize,
    pub(super) folded: bool,
    xc: Vec<i32>,
    ys: Vec<i32>,
}

impl ProductTable {
    pub(super) fn new(t: &AngleTable, w: i32, h: i32) -> Self {
        let na = t.base.len();
        let folded = t.cells <= 1 << 16;
        let mut xc = Vec::with_capacity(w as usize * na);
        for x in 0..w {
            if folded {
                xc.extend(
                    t.cos_fx
                        .iter()
                        .zip(&t.base)
                        .map(|(&c, &b)| (x * c).wrapping_add(b.wrapping_shl(16))),
                );
            } else {
                xc.extend(t.cos_fx.iter().map(|&c| x * c));
            }
        }
        let mut ys = Vec::with_capacity(h as usize * na);
        for y in 0..h {
            ys.extend(t.sin_fx.iter().map(|&s| y * s + 32768));
        }
        Self { na, folded, xc, ys }
    }

    /// The same indices as [`AngleTable::indices`], as `u16` (folded tables only).
    #[inline]
    fn indices16(&self, x: i32, y: i32, out: &mut [u16]) {
        debug_assert!(self.folded);
        let xc = &self.xc[x as usize * self.na..(x as usize + 1) * self.na];
        let ys = &self.ys[y as usize * self.na..(y as usize + 1) * self.na];
        for (o, (&a, &b)) in out.iter_mut().zip(xc.iter().zip(ys)) {
            *o = ((a as u32).wrapping_add(b as u32) >> 16) as u16;
        }
    }

    /// The same indices as [`AngleTable::indices`].
    #[inline]
    pub(super) fn indices(&self, t: &AngleTable, x: i32, y: i32, out: &mut [u32]) {
        let xc = &self.xc[x as usize * self.na..(x as usize + 1) * self.na];
        let ys = &self.ys[y as usize * self.na..(y as usize + 1) * self.na];
        if self.folded {
            for (o, (&a, &b)) in out.iter_mut().zip(xc.iter().zip(ys)) {
                *o = (a as u32).wrapping_add(b as u32) >> 16;
            }
        } else {
            for (o, ((&a, &b), &base)) in out.iter_mut().zip(xc.iter().zip(ys).zip(&t.base)) {
                *o = (((a + b) >> 16) + base) as u32;
            }
        }
    }
}

/// An accumulator cell type (i16 for frame-sized images, i32 beyond).
pub(super) trait VoteCell: Copy + Default + Ord {
    const MIN: Self;
    /// Adds one vote and returns the new count.
    fn vote(&mut self) -> Self;
    fn unvote(&mut self);
    fn count(self) -> i32;
}

macro_rules! vote_cell {
    ($($t:ty),*) => {$(
        impl VoteCell for $t {
            const MIN: Self = <$t>::MIN;
            #[inline]
            fn vote(&mut self) -> Self {
                *self += 1;
                *self
            }
            #[inline]
            fn unvote(&mut self) {
                *self -= 1;
            }
            #[inline]
            fn count(self) -> i32 {
                i32::from(self)
            }
        }
    )*};
}
vote_cell!(i16, i32);

/// The accumulator as the vote loop sees it: per-angle cell indices of a pixel and the cell
/// at an index.
pub(super) trait Accumulator {
    type Cell: VoteCell;
    type Index: Copy + Default;
    fn indices(&self, tables: &(AngleTable, ProductTable), x: i32, y: i32, out: &mut [Self::Index]);
    fn cell(&mut self, i: Self::Index) -> &mut Self::Cell;
}

/// At most 2^16 cells (folded tables): a `u16` index is always in range, so the scatter
/// needs no bounds checks, and the indices take half the space.
pub(super) struct Folded<'a, T>(pub(super) &'a mut [T; 1 << 16]);

impl<T: VoteCell> Accumulator for Folded<'_, T> {
    type Cell = T;
    type Index = u16;
    #[inline]
    fn indices(&self, (_, prod): &(AngleTable, ProductTable), x: i32, y: i32, out: &mut [u16]) {
        prod.indices16(x, y, out);
    }
    #[inline]
    fn cell(&mut self, i: u16) -> &mut T {
        &mut self.0[usize::from(i)]
    }
}

/// Any number of cells, `u32` indices.
pub(super) struct Wide<'a, T>(pub(super) &'a mut [T]);

impl<T: VoteCell> Accumulator for Wide<'_, T> {
    type Cell = T;
    type Index = u32;
    #[inline]
    fn indices(&self, (t, prod): &(AngleTable, ProductTable), x: i32, y: i32, out: &mut [u32]) {
        prod.indices(t, x, y, out);
    }
    #[inline]
    fn cell(&mut self, i: u32) -> &mut T {
        &mut self.0[i as usize]
    }
}
