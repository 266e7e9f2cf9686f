//! Safe, allocation-free parallel passes: a view of several mutable arrays is
//! split in half recursively (at row boundaries) and the halves run under
//! `rayon::join`, so each task owns its slice of every array.

/// A set of equally long mutable slices that can be split together.
pub trait Split: Sized + Send {
    fn len(&self) -> usize;
    fn split_at(self, mid: usize) -> (Self, Self);
}

/// Runs `f` on chunks of `view` of at least `grain` elements, split at multiples
/// of `unit`; in parallel when `parallel`, else as one call.
pub fn for_chunks<V: Split>(view: V, unit: usize, grain: usize, parallel: bool, f: &(impl Fn(V) + Sync)) {
    let units = view.len() / unit;
    if !parallel || view.len() < 2 * grain || units < 2 {
        f(view);
        return;
    }
    let (a, b) = view.split_at(units / 2 * unit);
    rayon::join(|| for_chunks(a, unit, grain, true, f), || for_chunks(b, unit, grain, true, f));
}

/// Declares a view struct of named `[&mut [T]; 3]` and `&mut [T]` fields with its `Split`.
macro_rules! view {
    ($name:ident { $($v3:ident),* $(; $($v1:ident),*)? }) => {
        pub struct $name<'a, T> {
            pub start: usize,
            $(pub $v3: [&'a mut [T]; 3],)*
            $($(pub $v1: &'a mut [T],)*)?
        }
        impl<'a, T: Send> $crate::cpu::chunks::Split for $name<'a, T> {
            fn len(&self) -> usize {
                view!(@first self $($v3),* $($(; $v1)*)?)
            }
            fn split_at(self, mid: usize) -> (Self, Self) {
                $(let [x, y, z] = self.$v3;
                  let (x0, x1) = x.split_at_mut(mid);
                  let (y0, y1) = y.split_at_mut(mid);
                  let (z0, z1) = z.split_at_mut(mid);
                  let $v3 = ([x0, y0, z0], [x1, y1, z1]);)*
                $($(let $v1 = self.$v1.split_at_mut(mid);)*)?
                (
                    $name { start: self.start, $($v3: $v3.0,)* $($($v1: $v1.0,)*)? },
                    $name { start: self.start + mid, $($v3: $v3.1,)* $($($v1: $v1.1,)*)? },
                )
            }
        }
    };
    (@first $s:ident $f:ident $(, $rest:ident)* $(; $r1:ident)*) => { $s.$f[0].len() };
}
pub(crate) use view;
