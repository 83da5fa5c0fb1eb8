//! # rpar-interp-spline
//!
//! Path interpolation for rpar (thesis §4.4, eq. 4.5, Appendix A; §5.3.2;
//! §5.3.4.2):
//!
//! * [`cubic`]: clamped and natural cubic splines through control points, per
//!   coordinate, from the tridiagonal systems of Appendix A solved in O(n)
//!   ([`tridiagonal`]); [`linear`]: the piecewise-linear baseline.
//! * [`stamps`]: chord-length (eq. 4.5) or uniform knot stamps; the path
//!   parameter `s ∈ [0, 1]` is the normalised stamp, so `dp/ds` has units of
//!   m per unit s (≈ the total chord length for chord-length stamps).
//! * [`SplinePath`]: the [`GeometricPath`](rpar_sdk::GeometricPath) of every
//!   scheme, with adaptive Gauss–Legendre arc length per segment and a fast
//!   arc-length inverse (eq. 5.4) ([`arc_length`]).
//! * [`editor`]: control points edited one at a time with an O(n) refit.
//! * [`curve_model`]: a robust least-squares B-spline ([`bspline`]) of a
//!   noisy traced demonstration, with GCV-chosen knot count (§5.3.2).
//! * [`orientation`]: the spherical cubic and piecewise slerp of unit
//!   quaternions; with [`ScalarSpline`](cubic::ScalarSpline) the providers'
//!   rotation and scalar profiles (`Interpolator::fit_rotations`,
//!   `fit_scalar`), and [`CurveModel`] their smoothing fit.
//! * [`InterpSplinePlugin`] registers the providers `interp/clamped-cubic`,
//!   `interp/natural-cubic` and `interp/linear` ([`provider`]).
//!
//! ```
//! use rpar_interp_spline::InterpSplinePlugin;
//! use rpar_sdk::prelude::*;
//! use rpar_sdk::registry::InterpolatorKind;
//!
//! let mut registry = Registry::new();
//! registry.add_plugin(&InterpSplinePlugin).unwrap();
//! let interp = registry
//!     .create::<InterpolatorKind>("interp/clamped-cubic", &ProviderConfig::default())
//!     .unwrap();
//! let pts = [Point3::new(0.0, 0.0, 0.0), Point3::new(0.1, 0.1, 0.0), Point3::new(0.2, 0.0, 0.1)];
//! let path = interp.fit(&pts, &FitOptions::default()).unwrap();
//! assert!((path.position(1.0) - pts[2]).norm() < 1e-12);
//! assert!(path.d1(0.0).norm() < 1e-12); // zero end tangents by default (§4.4)
//! ```

// `!(x > 0.0)` is used on purpose throughout: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod arc_length;
pub mod bspline;
pub mod cubic;
pub mod curve_model;
pub mod editor;
pub mod linear;
pub mod orientation;
pub mod piecewise;
pub mod provider;
pub mod spline_path;
pub mod stamps;
pub mod tridiagonal;

pub use curve_model::{CurveModel, CurveModelOptions};
pub use editor::{EditError, SplineEditor};
pub use provider::{InterpScheme, SplineInterpolator};
pub use spline_path::{Scheme, SplinePath};

use rpar_sdk::registry::InterpolatorKind;
use rpar_sdk::{Interpolator, ProviderConfig, ProviderError, ProviderInfo, Registry, RegistryError, RparPlugin};

/// The plugin door of this crate: registers `interp/clamped-cubic` (first,
/// so the default interpolator), `interp/natural-cubic` and `interp/linear`.
#[derive(Clone, Copy, Debug, Default)]
pub struct InterpSplinePlugin;

impl RparPlugin for InterpSplinePlugin {
    fn name(&self) -> &str {
        env!("CARGO_PKG_NAME")
    }

    fn build(&self, registry: &mut Registry) -> Result<(), RegistryError> {
        for scheme in InterpScheme::ALL {
            let info = ProviderInfo::builtin(
                scheme.id(),
                env!("CARGO_PKG_NAME"),
                env!("CARGO_PKG_VERSION"),
                scheme.description(),
            )?
            .with_options(&["stamps"]);
            registry.register::<InterpolatorKind>(
                info,
                move |cfg: &ProviderConfig| -> Result<Box<dyn Interpolator>, ProviderError> {
                    Ok(Box::new(SplineInterpolator::from_config(scheme, cfg)?))
                },
            )?;
        }
        Ok(())
    }
}
