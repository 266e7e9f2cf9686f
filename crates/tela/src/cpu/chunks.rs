//! Safe, allocation-free parallel passes: a view of several mutable arrays is
//! split at band boundaries and the halves run under `rayon::join`, so each
//! task owns its rows of every array it writes.

/// A set of equally long mutable slices that can be split together.
pub trait Split: Sized + Send {
    fn split_at(self, mid: usize) -> (Self, Self);
}

/// Declares a view struct of named `[&mut [T]; 3]` fields with its `Split`.
macro_rules! view {
    ($name:ident { $($v3:ident),* }) => {
        pub struct $name<'a, T> {
            pub start: usize,
            $(pub $v3: [&'a mut [T]; 3],)*
        }
        impl<'a, T: Send> $name<'a, T> {
            /// Reborrows elements `at..at + len` of every array.
            #[allow(dead_code)]
            pub fn sub(&mut self, at: usize, len: usize) -> $name<'_, T> {
                $name {
                    start: self.start + at,
                    $($v3: self.$v3.each_mut().map(|c| &mut c[at..at + len]),)*
                }
            }
        }
        impl<'a, T: Send> $crate::cpu::chunks::Split for $name<'a, T> {
            fn split_at(self, mid: usize) -> (Self, Self) {
                $(let [x, y, z] = self.$v3;
                  let (x0, x1) = x.split_at_mut(mid);
                  let (y0, y1) = y.split_at_mut(mid);
                  let (z0, z1) = z.split_at_mut(mid);
                  let $v3 = ([x0, y0, z0], [x1, y1, z1]);)*
                (
                    $name { start: self.start, $($v3: $v3.0,)* },
                    $name { start: self.start + mid, $($v3: $v3.1,)* },
                )
            }
        }
    };
}
pub(crate) use view;
