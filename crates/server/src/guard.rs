//! Which requests the server answers: those addressed to it by an IP address or `localhost`
//! with its port (a page that a DNS name was rebound to 127.0.0.1 sends its own name, and is
//! refused), and, where a browser says which page sent a request, from a page of the server
//! itself (another site's page cannot drive it, even with a request that needs no preflight).

use std::net::IpAddr;

/// Whether a `Host` header names this server: an IP address or `localhost`, at `port`.
pub fn host_allowed(host: &str, port: u16) -> bool {
    // Without a port the Host names port 80 (an IPv6 literal is bracketed, so its colons
    // are not a port's).
    let (name, p) = match host.rsplit_once(':') {
        Some((n, p)) if !n.is_empty() && !p.ends_with(']') => (n, p.parse::<u16>().ok()),
        _ => (host, Some(80)),
    };
    if name.is_empty() || p != Some(port) {
        return false;
    }
    let name = name.strip_prefix('[').and_then(|n| n.strip_suffix(']')).unwrap_or(name);
    name.eq_ignore_ascii_case("localhost") || name.parse::<IpAddr>().is_ok()
}

/// Whether an `Origin` header is this server's own page, reached at `host`.
pub fn origin_allowed(origin: &str, host: &str) -> bool {
    origin.strip_prefix("http://").is_some_and(|o| o.eq_ignore_ascii_case(host))
}
