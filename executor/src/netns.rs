//! A real network link for tests and benchmarks: two Linux network namespaces joined by a
//! veth pair, with the impairments this kernel can make without netem: random loss and a
//! cut with nftables (`numgen random`, a drop rule, on what leaves either end), a
//! bandwidth limit with tc tbf. A delay has to be made in user space
//! (`paracord-ros2-sim --delay`). Needs root, iproute2 and nftables; both namespaces (and
//! the veth pair with them) are deleted on drop.

use std::process::Command;

/// Why the link could not be made or changed.
#[derive(Debug, thiserror::Error)]
pub enum NetnsError {
    /// A command failed.
    #[error("{command}: {why}")]
    Command {
        /// The command.
        command: String,
        /// Its error output, or why it could not run.
        why: String,
    },
}

fn run(cmd: &[&str]) -> Result<(), NetnsError> {
    let fail = |why: String| NetnsError::Command {
        command: cmd.join(" "),
        why,
    };
    let out = Command::new(cmd[0])
        .args(&cmd[1..])
        .output()
        .map_err(|e| fail(e.to_string()))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(fail(
            String::from_utf8_lossy(&out.stderr).trim().to_string(),
        ))
    }
}

/// Two network namespaces, `a` and `b`, joined by a veth pair (`dev_a` in `a` with
/// 10.231.N.1/24, `dev_b` in `b` with 10.231.N.2/24), each with a multicast route over the
/// link (DDS discovers its peers by multicast) and an nftables chain for impairments.
pub struct NetnsPair {
    /// The first namespace (the executor's side).
    pub a: String,
    /// The second namespace (the robots' side).
    pub b: String,
    /// The veth end in `a`.
    pub dev_a: String,
    /// The veth end in `b`.
    pub dev_b: String,
}

impl NetnsPair {
    /// Makes the pair numbered `n` (names `pc-N-exec`, `pc-N-robots`; devices `pcNa`,
    /// `pcNb`, at most 15 bytes for n below 10^11). A failure names the command, and
    /// whatever was made is deleted.
    pub fn new(n: u32) -> Result<NetnsPair, NetnsError> {
        let pair = NetnsPair {
            a: format!("pc-{n}-exec"),
            b: format!("pc-{n}-robots"),
            dev_a: format!("pc{n}a"),
            dev_b: format!("pc{n}b"),
        };
        let subnet = n % 250;
        let (a, b, da, db) = (&pair.a, &pair.b, &pair.dev_a, &pair.dev_b);
        let addr_a = format!("10.231.{subnet}.1/24");
        let addr_b = format!("10.231.{subnet}.2/24");
        let steps: Vec<Vec<&str>> = vec![
            vec!["ip", "netns", "add", a],
            vec!["ip", "netns", "add", b],
            vec!["ip", "link", "add", da, "type", "veth", "peer", "name", db],
            vec!["ip", "link", "set", da, "netns", a],
            vec!["ip", "link", "set", db, "netns", b],
            vec!["ip", "-n", a, "addr", "add", &addr_a, "dev", da],
            vec!["ip", "-n", b, "addr", "add", &addr_b, "dev", db],
            vec!["ip", "-n", a, "link", "set", "lo", "up"],
            vec!["ip", "-n", b, "link", "set", "lo", "up"],
            vec!["ip", "-n", a, "link", "set", da, "up"],
            vec!["ip", "-n", b, "link", "set", db, "up"],
            vec!["ip", "-n", a, "route", "add", "224.0.0.0/4", "dev", da],
            vec!["ip", "-n", b, "route", "add", "224.0.0.0/4", "dev", db],
            vec![
                "ip", "netns", "exec", a, "nft", "add", "table", "inet", "impair",
            ],
            vec![
                "ip", "netns", "exec", b, "nft", "add", "table", "inet", "impair",
            ],
        ];
        for s in &steps {
            // (On failure `pair` drops here and deletes what was made.)
            run(s)?;
        }
        for ns in [a, b] {
            run(&[
                "ip",
                "netns",
                "exec",
                ns,
                "nft",
                "add",
                "chain",
                "inet",
                "impair",
                "out",
                "{ type filter hook output priority 0; }",
            ])?;
        }
        Ok(pair)
    }

    fn ends(&self) -> [(&str, &str); 2] {
        [(&self.a, &self.dev_a), (&self.b, &self.dev_b)]
    }

    /// Every packet leaving either end dropped with probability `percent` / 100 (replacing
    /// any loss or cut before).
    pub fn loss(&self, percent: u32) -> Result<(), NetnsError> {
        self.clear()?;
        let p = percent.to_string();
        for (ns, dev) in self.ends() {
            run(&[
                "ip", "netns", "exec", ns, "nft", "add", "rule", "inet", "impair", "out",
                "oifname", dev, "numgen", "random", "mod", "100", "<", &p, "drop",
            ])?;
        }
        Ok(())
    }

    /// Every packet leaving either end dropped: the link is cut.
    pub fn cut(&self) -> Result<(), NetnsError> {
        self.clear()?;
        for (ns, dev) in self.ends() {
            run(&[
                "ip", "netns", "exec", ns, "nft", "add", "rule", "inet", "impair", "out",
                "oifname", dev, "drop",
            ])?;
        }
        Ok(())
    }

    /// No loss and no cut.
    pub fn clear(&self) -> Result<(), NetnsError> {
        for (ns, _) in self.ends() {
            run(&[
                "ip", "netns", "exec", ns, "nft", "flush", "chain", "inet", "impair", "out",
            ])?;
        }
        Ok(())
    }

    /// Both ends limited to `rate` (tc tbf, e.g. "4mbit").
    pub fn bandwidth(&self, rate: &str) -> Result<(), NetnsError> {
        for (ns, dev) in self.ends() {
            run(&[
                "ip", "netns", "exec", ns, "tc", "qdisc", "replace", "dev", dev, "root", "tbf",
                "rate", rate, "burst", "32kbit", "latency", "100ms",
            ])?;
        }
        Ok(())
    }
}

impl Drop for NetnsPair {
    fn drop(&mut self) {
        // The veth pair goes with its namespaces.
        let _ = run(&["ip", "netns", "del", &self.a]);
        let _ = run(&["ip", "netns", "del", &self.b]);
    }
}
