//! What a dual number's real part is held to against the f64 kernel.

use nalgebra::Vector3;

/// The real part of a kernel on dual numbers is the f64 kernel's value: exactly, unless the
/// target has FMA, where the f64 kernel fuses its multiply-adds (one rounding each) and a dual
/// number's `mul_add` is a product and a sum (two), or the kernel `divides` (eq24 divides its
/// centre of mass by the total mass, `codegen/src/scalar/quotients.rs`: one rounding in f64,
/// where num-dual's quotient is a product by the reciprocal, two), so within 1e-13 relative.
pub fn assert_real_part_is_the_value(real: Vector3<f64>, value: Vector3<f64>, divides: bool) {
    if cfg!(target_feature = "fma") || divides {
        assert!(
            (real - value).norm() <= 1e-13 * value.norm().max(1.0),
            "{real:?} {value:?}"
        );
    } else {
        assert_eq!(real, value);
    }
}
