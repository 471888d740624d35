//! whitted's measuring tools, outside the renderer library: the backend benchmark behind
//! `whitted bench` ([`bench`](mod@bench)), the accuracy-against-time study behind `whitted tradeoff`
//! ([`tradeoff`]), the HTML pages both write ([`html`]) and the loader contracts the fuzz
//! targets check ([`fuzzing`]); their charts are drawn by [`chart`], as SVG whose marks
//! carry their data.
//!
//! They sit above every layer of the renderer and use only its public API (plus the
//! raw-Embree ceiling, which the library compiles only for them, behind its `raw-embree`
//! feature).
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod bench;
pub mod chart;
pub mod fuzzing;
pub mod html;
pub mod machine;
pub mod palette;
pub mod stats;
pub mod tradeoff;
