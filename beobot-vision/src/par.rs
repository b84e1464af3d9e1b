//! The data-parallel primitives the algorithms use: rayon's with the `parallel` feature, and
//! serial stand-ins with the same names without it, so every `…_parallel` entry point and
//! `parallel: bool` path compiles either way and gives the same result.

// Without the feature some stand-ins go unused, depending on the other features.
#![cfg_attr(not(feature = "parallel"), allow(dead_code, unused_imports))]

#[cfg(feature = "parallel")]
pub(crate) use rayon::{current_num_threads, iter::repeat_n, prelude};

/// One thread: the serial build.
#[cfg(not(feature = "parallel"))]
pub(crate) fn current_num_threads() -> usize {
    1
}

#[cfg(not(feature = "parallel"))]
pub(crate) use std::iter::repeat_n;

#[cfg(not(feature = "parallel"))]
pub(crate) mod prelude {
    //! Serial iterators under rayon's method names.

    /// `par_iter` and `par_chunks` on slices.
    pub(crate) trait ParSlice<T> {
        fn par_iter(&self) -> std::slice::Iter<'_, T>;
        fn par_chunks(&self, n: usize) -> std::slice::Chunks<'_, T>;
    }

    impl<T> ParSlice<T> for [T] {
        fn par_iter(&self) -> std::slice::Iter<'_, T> {
            self.iter()
        }
        fn par_chunks(&self, n: usize) -> std::slice::Chunks<'_, T> {
            self.chunks(n)
        }
    }

    /// `par_chunks_mut` on slices.
    pub(crate) trait ParSliceMut<T> {
        fn par_chunks_mut(&mut self, n: usize) -> std::slice::ChunksMut<'_, T>;
    }

    impl<T> ParSliceMut<T> for [T] {
        fn par_chunks_mut(&mut self, n: usize) -> std::slice::ChunksMut<'_, T> {
            self.chunks_mut(n)
        }
    }

    /// `into_par_iter` on anything iterable.
    pub(crate) trait IntoPar: IntoIterator + Sized {
        fn into_par_iter(self) -> Self::IntoIter {
            self.into_iter()
        }
    }

    impl<I: IntoIterator> IntoPar for I {}

    /// `par_extend` on vectors.
    pub(crate) trait ParExtend<T> {
        fn par_extend<I: IntoIterator<Item = T>>(&mut self, items: I);
    }

    impl<T> ParExtend<T> for Vec<T> {
        fn par_extend<I: IntoIterator<Item = T>>(&mut self, items: I) {
            self.extend(items);
        }
    }

    /// rayon's iterator adaptors that std lacks.
    pub(crate) trait SerialIter: Iterator + Sized {
        fn flat_map_iter<U: IntoIterator, F: FnMut(Self::Item) -> U>(
            self,
            f: F,
        ) -> std::iter::FlatMap<Self, U, F> {
            self.flat_map(f)
        }

        fn map_init<T, R, I: Fn() -> T, F: Fn(&mut T, Self::Item) -> R>(
            self,
            init: I,
            f: F,
        ) -> impl Iterator<Item = R> {
            let mut state = init();
            self.map(move |x| f(&mut state, x))
        }

        fn flatten_iter(self) -> std::iter::Flatten<Self>
        where
            Self::Item: IntoIterator,
        {
            self.flatten()
        }

        fn for_each_init<T, I: Fn() -> T, F: Fn(&mut T, Self::Item)>(self, init: I, f: F) {
            let mut state = init();
            self.for_each(|x| f(&mut state, x));
        }
    }

    impl<It: Iterator> SerialIter for It {}
}
