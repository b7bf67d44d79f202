//! 3D tracking on the host: rendered scenes read frame by frame ([`scenes`]), the front end
//! scored on them ([`frontend_eval`]), the stereo tracker run and scored ([`eval`]), gestures
//! recognised from what it tracks ([`recognize`]), the whole pipeline timed beside OpenCV
//! ([`mod@bench`]).

pub mod bench;
pub mod eval;
pub mod frontend_eval;
pub mod recognize;
pub mod scenes;
