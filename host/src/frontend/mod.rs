//! The front end on the host: frames from files, the background and skin stages run over
//! them and scored, and the benchmarks beside OpenCV.
//!
//! | file | what |
//! |---|---|
//! | [`color`] | RGB ↔ YUV (BT.601), the one conversion |
//! | [`frames`] | image folders and Y4M files → packed YUYV frames |
//! | [`background`] | the background model over a sequence, CDnet scoring |
//! | [`skin`] | skin tables and marked images, training, block cross-validation |
//! | [`bench`](mod@bench) | background and labelling beside OpenCV, one thread each |

pub mod background;
pub mod bench;
pub mod color;
pub mod frames;
pub mod skin;
