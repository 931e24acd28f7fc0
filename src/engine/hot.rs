//! The one place for the hot loops' target list (a file of its own, on the engine's ground floor,
//! so that the loops that use it import downwards).

/// Compile a hot loop (a function) twice, for baseline x86-64 and for its AVX2 level; the
/// `multiversion` crate picks one at run time.
macro_rules! hot_loop {
    ($item:item) => {
        #[multiversion::multiversion(targets("x86_64+avx+avx2+fma+bmi1+bmi2+lzcnt+popcnt"))]
        $item
    };
}
pub(crate) use hot_loop;
