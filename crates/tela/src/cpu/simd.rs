//! The SIMD level the CPU backend's sweeps are compiled for, chosen once at
//! set-up: the widest the CPU has (runtime detection), or a lower one asked
//! for (`TELA_SIMD` or `CpuOptions::simd`), so that levels can be compared in
//! one run.
//!
//! Each sweep is compiled once per level: the same Rust code, inlined into a
//! wrapper that enables the level's target features, so LLVM vectorises it
//! with that width. No level may fuse a multiply and an add into one FMA
//! (Rust never contracts float expressions), and vector `sqrt` and division
//! are correctly rounded, so every level gives the same bits as SSE2, in f32
//! and f64 (tested in tests/simd.rs).

use serde::Serialize;

/// A set of vector instructions the sweeps can be compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum SimdLevel {
    /// x86-64's baseline, 128-bit (and any other architecture's baseline).
    Sse2,
    /// 256-bit AVX2 with FMA available.
    Avx2,
    /// 512-bit AVX-512 (F, VL).
    Avx512,
    /// aarch64's 128-bit NEON (its baseline).
    Neon,
}

impl SimdLevel {
    /// Every level, narrowest first.
    pub const ALL: [SimdLevel; 4] = [Self::Sse2, Self::Avx2, Self::Avx512, Self::Neon];

    /// The name used by `TELA_SIMD` and reports.
    pub fn name(self) -> &'static str {
        match self {
            Self::Sse2 => "sse2",
            Self::Avx2 => "avx2",
            Self::Avx512 => "avx512",
            Self::Neon => "neon",
        }
    }

    /// Whether this CPU runs the level.
    pub fn available(self) -> bool {
        match self {
            #[cfg(target_arch = "x86_64")]
            Self::Sse2 => true,
            #[cfg(target_arch = "x86_64")]
            Self::Avx2 => is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma"),
            #[cfg(target_arch = "x86_64")]
            Self::Avx512 => {
                is_x86_feature_detected!("avx512f")
                    && is_x86_feature_detected!("avx512vl")
                    && is_x86_feature_detected!("avx2")
                    && is_x86_feature_detected!("fma")
            }
            #[cfg(target_arch = "aarch64")]
            Self::Neon => true,
            _ => false,
        }
    }

    /// The widest level this CPU runs.
    pub fn best() -> SimdLevel {
        Self::ALL.into_iter().filter(|l| l.available()).max_by_key(|l| l.width_bits()).unwrap_or(Self::Sse2)
    }

    /// Vector width in bits.
    pub fn width_bits(self) -> u32 {
        match self {
            Self::Sse2 | Self::Neon => 128,
            Self::Avx2 => 256,
            Self::Avx512 => 512,
        }
    }

    /// `wanted` if this CPU runs it, else an error naming what it does run.
    pub fn choose(wanted: Option<SimdLevel>) -> Result<SimdLevel, String> {
        match wanted {
            None => Ok(Self::best()),
            Some(l) if l.available() => Ok(l),
            Some(l) => Err(format!(
                "this CPU does not run SIMD level {}\n  fix: use one of: {}",
                l.name(),
                Self::ALL.iter().filter(|l| l.available()).map(|l| l.name()).collect::<Vec<_>>().join(", ")
            )),
        }
    }
}

impl std::str::FromStr for SimdLevel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|l| l.name() == s)
            .ok_or_else(|| format!("unknown SIMD level `{s}`: use sse2, avx2, avx512 or neon"))
    }
}

impl std::fmt::Display for SimdLevel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Defines `$name` dispatching on a [`SimdLevel`] to copies of `$body`
/// (an `#[inline(always)]` function, generic over one type or not) compiled
/// with each level's features.
macro_rules! dispatch {
    ($(#[$m:meta])* $vis:vis fn $name:ident<$t:ident: $bound:path>($($arg:ident: $ty:ty),*) => $body:ident) => {
        $(#[$m])*
        $vis fn $name<$t: $bound>(simd: $crate::cpu::SimdLevel, $($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2,fma")]
            fn avx2<$t: $bound>($($arg: $ty),*) {
                $body($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
            fn avx512<$t: $bound>($($arg: $ty),*) {
                $body($($arg),*)
            }
            $crate::cpu::dispatch!(@match simd, avx2, avx512, $body, $($arg),*)
        }
    };
    ($(#[$m:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),*) => $body:path) => {
        $(#[$m])*
        $vis fn $name(simd: $crate::cpu::SimdLevel, $($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2,fma")]
            fn avx2($($arg: $ty),*) {
                $body($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
            fn avx512($($arg: $ty),*) {
                $body($($arg),*)
            }
            $crate::cpu::dispatch!(@match simd, avx2, avx512, $body, $($arg),*)
        }
    };
    (@match $simd:ident, $avx2:ident, $avx512:ident, $body:path, $($arg:ident),*) => {
        match $simd {
            // SAFETY: a level is only chosen where `SimdLevel::available` detected its features.
            #[cfg(target_arch = "x86_64")]
            $crate::cpu::SimdLevel::Avx2 => unsafe { $avx2($($arg),*) },
            #[cfg(target_arch = "x86_64")]
            $crate::cpu::SimdLevel::Avx512 => unsafe { $avx512($($arg),*) },
            _ => $body($($arg),*),
        }
    };
}
pub(crate) use dispatch;
