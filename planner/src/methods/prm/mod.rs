//! The paper's roadmap method (`--method prm`): a probabilistic roadmap of the
//! coordination space ([`roadmap`]: sampling with transfer, k-nearest connection, the
//! delay plan's legs as candidate edges) searched by A* ([`search`]).

pub mod roadmap;
pub mod search;
