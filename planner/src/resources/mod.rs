//! What planning may spend: time ([`budget`], the deadline of `paracord plan
//! --time-limit` and the notes of what it cut short) and memory ([`need`], the estimate
//! that refuses a scenario too large to plan, before anything is allocated).

pub mod budget;
pub mod need;
