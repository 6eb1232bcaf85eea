//! The error type of attn-core.

/// Everything that can go wrong in attn-core.
///
/// The type is small and `Copy` (no `String`), so that it can be returned from hot paths; the
/// variants carry the offending values. Configuration is validated when a map, tracker or model
/// is built, so per-frame calls rarely fail at all.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A parameter is outside its valid range.
    #[error("invalid `{name}` = {value}: must be {expected}")]
    InvalidParameter {
        /// The parameter's name, as in the API.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The valid range, in words.
        expected: &'static str,
    },
    /// The point cloud has no finite point.
    #[error("the point cloud has no finite points ({dropped} non-finite points dropped)")]
    EmptyCloud {
        /// How many non-finite points were dropped.
        dropped: usize,
    },
    /// The point cloud is larger than attn can index (`u32` indices).
    #[error("the point cloud has {len} points; at most {max} are supported")]
    CloudTooLarge {
        /// Points given.
        len: usize,
        /// The limit.
        max: usize,
    },
    /// A quaternion is far from unit norm (it is normalised silently when close).
    #[error("quaternion norm is {norm}, not 1 (zero or badly scaled orientation)")]
    NonUnitQuaternion {
        /// The norm found.
        norm: f64,
    },
    /// A buffer given to an `*_into` method has the wrong length.
    #[error("output buffer has length {found}, expected {expected}")]
    BufferLength {
        /// The length needed.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// Frames must come in non-decreasing time order.
    #[error("frame at {timestamp_ns} ns is older than the previous frame at {previous_ns} ns")]
    TimeWentBackwards {
        /// The offending frame's time.
        timestamp_ns: u64,
        /// The previous frame's time.
        previous_ns: u64,
    },
    /// Fewer weighted points than mixture components.
    #[error("{points} weighted points cannot support {components} components")]
    TooFewPoints {
        /// Points with weight > 0.
        points: usize,
        /// Components asked for.
        components: usize,
    },
    /// Every weight is zero (nothing was attended).
    #[error("all attention weights are zero: nothing to fit (was anything in view?)")]
    ZeroWeights,
    /// A covariance could not be factored even after regularisation.
    #[error(
        "covariance of component {component} is not positive definite (a degenerate component): fit with fewer \
         components (attn fit --k; Python k=) or a larger covariance floor (Python reg_covar=)"
    )]
    NotPositiveDefinite {
        /// The component's index.
        component: usize,
    },
    /// Two arrays that must match do not.
    #[error("length mismatch: {what} has {found} entries, expected {expected}")]
    LengthMismatch {
        /// What was checked.
        what: &'static str,
        /// The length needed.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// A thread could not be started (the system's limit on threads or memory).
    #[error("cannot start a thread for {what} (the system's limit on threads or memory?)")]
    Thread {
        /// What the thread was for.
        what: &'static str,
    },
}

/// `Result` with attn-core's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

// Errors cross hot paths by value: keep them small.
const _: () = assert!(std::mem::size_of::<Error>() <= 48);

/// Checks that `value` is finite and strictly positive.
pub(crate) fn check_positive(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidParameter { name, value, expected: "finite and > 0" })
    }
}
