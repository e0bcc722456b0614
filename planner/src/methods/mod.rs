//! The coordination methods, each from a coordination space to timed plans: [`prm`] (the
//! paper's roadmap: sampling, A*, shortcutting), [`orders`] (passing orders at the
//! conflicts, timed exactly), [`grid`] (the lattice reference, an upper bound of the
//! optimum) and [`delay`] (the prioritised delay plan, the roadmap's seed and its
//! fallback); [`shortcut`] shortens the paths that the roadmap and the orders find, and
//! [`outcome`] is what every method returns.

pub mod delay;
pub mod grid;
pub mod orders;
pub mod outcome;
pub mod prm;
pub mod shortcut;
