//! Who may use the server, checked on every request before any route runs:
//!
//! - **Host**: the request must name the server by its bound address, `localhost` or a name
//!   given with `--allow-host`, else 403. A page whose name an attacker rebinds to this
//!   machine's address (DNS rebinding) still sends its own name, and is refused.
//! - **Origin**: a request that names a foreign `Origin` gets 403; browsers send `Origin` on
//!   every cross-origin fetch and on every `POST`, so no other page can record, edit or read.
//! - **Token**: every `/api/...` request shows the server's token, as `Authorization: Bearer
//!   TOKEN` or in the cookie the page gets when opened as `/?token=TOKEN` (`HttpOnly`,
//!   `SameSite=Strict`), else 401. The comparison takes the same time wherever they differ.
//! - **Idle request bodies**: a body that sends nothing for the idle timeout ends with
//!   [`IdleTimeout`], so a driver that stops sending without closing cannot hold a recording
//!   open forever; what it sent is kept.
//!
//! The page and its assets load without the token (they hold no data) and tell how to get in.

use axum::body::{Body, HttpBody};
use axum::extract::{Query, Request, State};
use axum::http::uri::Authority;
use axum::http::{HeaderMap, HeaderValue, Method, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use serde::Deserialize;
use std::net::{IpAddr, SocketAddr};
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;
use subtle::ConstantTimeEq;

/// Random bytes of a generated token: 192 bits, as Jupyter's.
const TOKEN_BYTES: usize = 24;
/// Shortest token accepted from a file: anything shorter is guessable.
pub const MIN_TOKEN_CHARS: usize = 16;
/// How long a request body may send nothing before the server ends it, by default.
pub const DEFAULT_IDLE_TIMEOUT: Duration = Duration::from_secs(30);

/// The secret a client shows to use the API: letters, digits and `-._~` only, so it goes into
/// a URL and a cookie unescaped.
#[derive(Clone, PartialEq, Eq)]
pub struct Token(String);

impl std::fmt::Debug for Token {
    // Never in a log by accident.
    fn fmt(&self, formatter: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        formatter.write_str("Token(..)")
    }
}

impl Token {
    /// A new random token from the operating system's generator (48 hex digits).
    pub fn generate() -> Result<Token, String> {
        let mut bytes = [0u8; TOKEN_BYTES];
        getrandom::fill(&mut bytes).map_err(|err| format!("cannot draw a random token: {err}"))?;
        Ok(Token(
            bytes.iter().map(|byte| format!("{byte:02x}")).collect(),
        ))
    }

    /// Checks a token given as text (surrounding white space, e.g. a file's newline, ignored).
    pub fn parse(text: &str) -> Result<Token, String> {
        let token = text.trim();
        if let Some(bad) = token
            .chars()
            .find(|&c| !(c.is_ascii_alphanumeric() || "-._~".contains(c)))
        {
            return Err(format!(
                "a token holds only letters, digits and - . _ ~ (it goes into a URL and a \
                 cookie), not {bad:?}"
            ));
        }
        if token.len() < MIN_TOKEN_CHARS {
            return Err(format!(
                "a token has at least {MIN_TOKEN_CHARS} characters, this one {}",
                token.len()
            ));
        }
        Ok(Token(token.to_owned()))
    }

    /// Reads the token from `path`; if there is no such file, generates one and writes it
    /// there, readable by its owner only (mode 0600), so the next start has the same token.
    pub fn from_file(path: &Path) -> Result<Token, String> {
        let located = |err: String| format!("token file {}: {err}", path.display());
        match std::fs::read_to_string(path) {
            Ok(text) => {
                warn_if_readable_by_others(path);
                Token::parse(&text).map_err(located)
            }
            Err(err) if err.kind() == std::io::ErrorKind::NotFound => {
                let token = Token::generate()?;
                skillseg_io::write_atomic_private(path, |output| writeln!(output, "{}", token.0))
                    .map_err(|err| format!("cannot write the token file: {err}"))?;
                Ok(token)
            }
            Err(err) => Err(located(err.to_string())),
        }
    }

    /// The token as text, e.g. for the printed URL.
    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// Whether `candidate` is this token, in a time that does not depend on where they differ
    /// (it does on the length, which is no secret).
    pub fn matches(&self, candidate: &str) -> bool {
        self.0.as_bytes().ct_eq(candidate.as_bytes()).into()
    }
}

/// A token file others can read is as good as none; say so rather than refuse, as the owner
/// may have meant to share it with a group.
fn warn_if_readable_by_others(path: &Path) {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        if let Ok(metadata) = std::fs::metadata(path) {
            let mode = metadata.permissions().mode();
            if mode & 0o077 != 0 {
                eprintln!(
                    "warning: token file {} can be read by other users (mode {:o}); \
                     chmod 600 it",
                    path.display(),
                    mode & 0o777
                );
            }
        }
    }
    #[cfg(not(unix))]
    let _ = path;
}

/// The error a request body ends with when it sent nothing for the idle timeout.
#[derive(Debug, thiserror::Error)]
#[error("nothing received for {} s", .0.as_secs_f64())]
pub struct IdleTimeout(pub Duration);

impl IdleTimeout {
    /// The idle timeout behind a body error, if that is what ended the body.
    pub fn behind<'a>(err: &'a (dyn std::error::Error + 'static)) -> Option<&'a IdleTimeout> {
        let mut current = Some(err);
        while let Some(err) = current {
            if let Some(idle) = err.downcast_ref::<IdleTimeout>() {
                return Some(idle);
            }
            current = err.source();
        }
        None
    }
}

/// The checks every request passes; see the module documentation.
#[derive(Clone, Debug)]
pub struct Guard {
    addr: SocketAddr,
    token: Option<Token>,
    /// Further names of the server, lower case.
    allowed_hosts: Vec<String>,
    https: bool,
    idle_timeout: Duration,
}

impl Guard {
    /// A guard for a server at `addr` that asks for `token`; without one (`--no-token`) only
    /// on a loopback address, where no other machine can reach the server.
    pub fn new(addr: SocketAddr, token: Option<Token>) -> Result<Guard, String> {
        if token.is_none() && !addr.ip().is_loopback() {
            return Err(format!(
                "--no-token is only for a loopback address (127.0.0.1, ::1), not {}: on \
                 another address anyone on the network could use the server",
                addr.ip()
            ));
        }
        Ok(Guard {
            addr,
            token,
            allowed_hosts: Vec::new(),
            https: false,
            idle_timeout: DEFAULT_IDLE_TIMEOUT,
        })
    }

    /// Also admits requests that name the server `name` (a host name or address without a
    /// port), e.g. its name on the lab network or behind a reverse proxy.
    pub fn allow_host(mut self, name: &str) -> Result<Guard, String> {
        let host = Authority::try_from(name)
            .ok()
            .filter(|authority| authority.as_str() == authority.host() && !name.is_empty())
            .ok_or_else(|| {
                format!("--allow-host {name:?} is not a host name or address (without a port)")
            })?;
        self.allowed_hosts.push(normalized_host(host.host()));
        Ok(self)
    }

    /// Marks the server as served over HTTPS: the URL says so and the cookie is `Secure`.
    pub fn with_https(mut self, https: bool) -> Guard {
        self.https = https;
        self
    }

    /// How long a request body may send nothing before it is ended.
    pub fn with_idle_timeout(mut self, idle_timeout: Duration) -> Guard {
        self.idle_timeout = idle_timeout;
        self
    }

    /// The same guard at the address the server was bound to (the port, if 0 was asked for).
    pub fn bound_to(mut self, addr: SocketAddr) -> Guard {
        self.addr = addr;
        self
    }

    /// Where the server listens.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// How long a request body may send nothing.
    pub fn idle_timeout(&self) -> Duration {
        self.idle_timeout
    }

    /// The token asked for, if any.
    pub fn token(&self) -> Option<&Token> {
        self.token.as_ref()
    }

    /// The address of the page, with the token that logs the browser in and the session to
    /// open after `#`.
    pub fn url(&self, session: Option<&str>) -> String {
        let scheme = if self.https { "https" } else { "http" };
        let mut url = format!("{scheme}://{}/", self.addr);
        if let Some(token) = &self.token {
            url.push_str(&format!("?token={}", token.as_str()));
        }
        if let Some(session) = session {
            url.push_str(&format!("#{session}"));
        }
        url
    }

    /// The cookie that carries the token. Cookies are shared by every port of a host, so the
    /// name holds the port: two servers on one machine do not log each other out.
    pub fn cookie_name(&self) -> String {
        format!("skillseg-token-{}", self.addr.port())
    }

    /// Whether a request naming the server `host` (the `Host` header, port ignored) is for
    /// this server. Any address literal is admitted when bound to all addresses, as a
    /// rebinding attack always comes under a name.
    fn admits_host(&self, host: &str) -> bool {
        let host = normalized_host(host);
        if host == "localhost" || self.allowed_hosts.contains(&host) {
            return true;
        }
        match host.parse::<IpAddr>() {
            Ok(ip) => ip == self.addr.ip() || ip.is_loopback() || self.addr.ip().is_unspecified(),
            Err(_) => false,
        }
    }

    /// Whether the token shown with a request (bearer header or cookie) is right; the reason
    /// if not.
    fn check_token(&self, headers: &HeaderMap) -> Result<(), &'static str> {
        let Some(token) = &self.token else {
            return Ok(());
        };
        let bearer = headers
            .get_all(header::AUTHORIZATION)
            .iter()
            .filter_map(|value| value.to_str().ok())
            .filter_map(|value| value.split_once(' '))
            .filter(|(scheme, _)| scheme.eq_ignore_ascii_case("bearer"))
            .map(|(_, credentials)| credentials.trim());
        let name = self.cookie_name();
        let cookies = headers
            .get_all(header::COOKIE)
            .iter()
            .filter_map(|value| value.to_str().ok())
            .flat_map(|value| value.split(';'))
            .filter_map(|pair| pair.trim().split_once('='))
            .filter(|(key, _)| *key == name)
            .map(|(_, value)| value);
        let mut shown = bearer.chain(cookies).peekable();
        if shown.peek().is_none() {
            return Err("this server needs its token");
        }
        // Every candidate is compared, so the time does not tell which one came close.
        let right = shown.fold(false, |right, candidate| token.matches(candidate) | right);
        if right { Ok(()) } else { Err("wrong token") }
    }

    /// The `Set-Cookie` value that logs a browser in.
    fn login_cookie(&self, token: &Token) -> String {
        let secure = if self.https { "; Secure" } else { "" };
        format!(
            "{}={}; Path=/; HttpOnly; SameSite=Strict{secure}",
            self.cookie_name(),
            token.as_str()
        )
    }
}

/// A host name as compared: lower case, without brackets around an IPv6 address or a final
/// dot.
fn normalized_host(host: &str) -> String {
    let host = host.trim_start_matches('[').trim_end_matches(']');
    host.trim_end_matches('.').to_ascii_lowercase()
}

/// The host and port a request was sent to: the `Host` header, or the URI's authority (as
/// HTTP/2 sends it).
fn request_authority(request: &Request) -> Option<Authority> {
    let authority = match request.headers().get(header::HOST) {
        Some(value) => value.to_str().ok()?.parse().ok()?,
        None => request.uri().authority()?.clone(),
    };
    // A user name in front of the host is no part of a Host header.
    (!authority.as_str().contains('@')).then_some(authority)
}

/// Whether `origin` (an `Origin` header) is the origin of a page served by this server under
/// `authority`. Without a port in `authority` (as a reverse proxy may forward it), the
/// origin's must be its scheme's default.
fn same_origin(origin: &str, authority: &Authority) -> bool {
    let Some((scheme, rest)) = origin.split_once("://") else {
        return false; // "null": sandboxed frames, files, privacy redirects
    };
    let default_port = match scheme.to_ascii_lowercase().as_str() {
        "http" => 80,
        "https" => 443,
        _ => return false,
    };
    let Ok(origin) = rest.parse::<Authority>() else {
        return false;
    };
    let origin_port = origin.port_u16().unwrap_or(default_port);
    normalized_host(origin.host()) == normalized_host(authority.host())
        && authority.port_u16().unwrap_or(default_port) == origin_port
}

/// Requests that change something: an `Origin` that is not ours refuses them anywhere.
fn changes_state(method: &Method) -> bool {
    !matches!(*method, Method::GET | Method::HEAD | Method::OPTIONS)
}

fn refuse(status: StatusCode, message: String) -> Response {
    let body = axum::Json(serde_json::json!({ "error": message }));
    if status == StatusCode::UNAUTHORIZED {
        let challenge = HeaderValue::from_static("Bearer realm=\"skillseg\"");
        (status, [(header::WWW_AUTHENTICATE, challenge)], body).into_response()
    } else {
        (status, body).into_response()
    }
}

#[derive(Deserialize)]
struct LoginQuery {
    token: Option<String>,
}

/// The middleware: runs the checks, logs a browser in at `/?token=...`, limits idle request
/// bodies, and adds the headers that keep other pages from framing or sniffing ours.
pub async fn check(State(guard): State<Arc<Guard>>, request: Request, next: Next) -> Response {
    let mut response = admit(&guard, request, next).await;
    let headers = response.headers_mut();
    headers.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    headers.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static("frame-ancestors 'none'"),
    );
    headers.insert(
        header::REFERRER_POLICY,
        HeaderValue::from_static("no-referrer"),
    );
    response
}

async fn admit(guard: &Guard, mut request: Request, next: Next) -> Response {
    let Some(authority) = request_authority(&request) else {
        return refuse(
            StatusCode::BAD_REQUEST,
            "the request names no host (Host header)".to_owned(),
        );
    };
    if !guard.admits_host(authority.host()) {
        return refuse(
            StatusCode::FORBIDDEN,
            format!(
                "this server does not answer to the name {:?}; use {} or localhost, or start \
                 it with --allow-host {}",
                authority.host(),
                guard.addr.ip(),
                normalized_host(authority.host()),
            ),
        );
    }
    let path = request.uri().path();
    let api = path == "/api" || path.starts_with("/api/");
    if api || changes_state(request.method()) {
        let foreign = request
            .headers()
            .get_all(header::ORIGIN)
            .iter()
            .find(|origin| !origin.to_str().is_ok_and(|o| same_origin(o, &authority)));
        if let Some(origin) = foreign {
            return refuse(
                StatusCode::FORBIDDEN,
                format!(
                    "requests from pages of another origin ({}) are refused",
                    String::from_utf8_lossy(origin.as_bytes())
                ),
            );
        }
    }
    if api {
        if let Err(why) = guard.check_token(request.headers()) {
            return refuse(
                StatusCode::UNAUTHORIZED,
                format!(
                    "{why}: open the address `skillseg serve` printed (.../?token=...), or \
                     send the header Authorization: Bearer TOKEN"
                ),
            );
        }
    } else if let Some(response) = (path == "/").then(|| login(guard, &request)).flatten() {
        return response;
    }
    if !request.body().is_end_stream() {
        let body = std::mem::take(request.body_mut());
        *request.body_mut() = idle_limited(body, guard.idle_timeout);
    }
    next.run(request).await
}

/// `/?token=TOKEN` with the right token: sets the cookie and sends the browser on to `/`, so
/// the token leaves the address bar and the history (the `#session` stays). A wrong token
/// gets the page, which says so.
fn login(guard: &Guard, request: &Request) -> Option<Response> {
    let shown = Query::<LoginQuery>::try_from_uri(request.uri())
        .ok()?
        .0
        .token?;
    let cookie = match &guard.token {
        Some(token) if token.matches(&shown) => Some(guard.login_cookie(token)),
        Some(_) => return None,
        None => None, // nothing to log in to; just tidy the address
    };
    let mut response = (StatusCode::SEE_OTHER, [(header::LOCATION, "/")]).into_response();
    let headers = response.headers_mut();
    headers.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    if let Some(cookie) = cookie.and_then(|c| HeaderValue::try_from(c).ok()) {
        headers.insert(header::SET_COOKIE, cookie);
    }
    Some(response)
}

/// A body that ends with [`IdleTimeout`] when nothing arrives for `idle`.
fn idle_limited(body: Body, idle: Duration) -> Body {
    use tokio_stream::StreamExt;
    let chunks = body
        .into_data_stream()
        .timeout(idle)
        .map(move |chunk| match chunk {
            Ok(chunk) => chunk.map_err(axum::BoxError::from),
            Err(_elapsed) => Err(IdleTimeout(idle).into()),
        });
    Body::from_stream(chunks)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn guard() -> Guard {
        let token = Token::parse("0123456789abcdef0123").unwrap();
        Guard::new("127.0.0.1:8080".parse().unwrap(), Some(token)).unwrap()
    }

    #[test]
    fn tokens_are_random_and_checked() {
        let (a, b) = (Token::generate().unwrap(), Token::generate().unwrap());
        assert_ne!(a, b);
        assert_eq!(a.as_str().len(), 2 * TOKEN_BYTES);
        assert!(a.matches(a.as_str()) && !a.matches(b.as_str()) && !a.matches(""));
        assert!(!a.matches(&a.as_str()[1..]));
        assert_eq!(
            Token::parse(" abcdefghijklmnop\n").unwrap().as_str(),
            "abcdefghijklmnop"
        );
        assert!(Token::parse("short").unwrap_err().contains("at least 16"));
        assert!(
            Token::parse("abcdefghijklmnop;x")
                .unwrap_err()
                .contains("';'")
        );
        assert!(Token::parse("abcdefgh ijklmnop").is_err());
        assert_eq!(format!("{a:?}"), "Token(..)");
    }

    #[test]
    fn no_token_only_on_loopback() {
        assert!(Guard::new("127.0.0.1:0".parse().unwrap(), None).is_ok());
        assert!(Guard::new("[::1]:0".parse().unwrap(), None).is_ok());
        let err = Guard::new("0.0.0.0:8080".parse().unwrap(), None).unwrap_err();
        assert!(err.contains("--no-token"), "{err}");
        assert!(Guard::new("192.168.1.5:8080".parse().unwrap(), None).is_err());
    }

    #[test]
    fn hosts_are_the_bound_address_localhost_and_the_allowed_names() {
        let guard = guard().allow_host("Robot-PC.lab").unwrap();
        for host in [
            "127.0.0.1",
            "localhost",
            "LOCALHOST",
            "robot-pc.lab",
            "robot-pc.lab.",
        ] {
            assert!(guard.admits_host(host), "{host}");
        }
        for host in [
            "evil.example",
            "127.0.0.1.evil.example",
            "localhost.evil",
            "10.0.0.1",
        ] {
            assert!(!guard.admits_host(host), "{host}");
        }
        let everywhere = Guard::new("0.0.0.0:8080".parse().unwrap(), guard.token.clone()).unwrap();
        assert!(everywhere.admits_host("192.168.1.5") && everywhere.admits_host("[::1]"));
        assert!(!everywhere.admits_host("robot-pc.lab"));
        for bad in ["", "a:80", "a b", "http://a"] {
            assert!(guard.clone().allow_host(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn origins_match_scheme_host_and_port() {
        let with_port: Authority = "127.0.0.1:8080".parse().unwrap();
        assert!(same_origin("http://127.0.0.1:8080", &with_port));
        assert!(same_origin("https://127.0.0.1:8080", &with_port));
        assert!(!same_origin("http://127.0.0.1:9090", &with_port));
        assert!(!same_origin("http://localhost:8080", &with_port));
        assert!(!same_origin("null", &with_port));
        assert!(!same_origin("ftp://127.0.0.1:8080", &with_port));
        let proxied: Authority = "skillseg.lab".parse().unwrap();
        assert!(same_origin("https://skillseg.lab", &proxied));
        assert!(same_origin("http://SKILLSEG.lab:80", &proxied));
        assert!(!same_origin("https://skillseg.lab:8443", &proxied));
    }

    #[test]
    fn the_token_comes_as_a_bearer_header_or_the_cookie_of_this_port() {
        let guard = guard();
        let headers = |pairs: &[(header::HeaderName, &str)]| {
            let mut map = HeaderMap::new();
            for (name, value) in pairs {
                map.append(name.clone(), value.parse().unwrap());
            }
            map
        };
        let right = "0123456789abcdef0123";
        assert!(guard.check_token(&headers(&[])).is_err());
        let bearer = format!("Bearer {right}");
        assert!(
            guard
                .check_token(&headers(&[(header::AUTHORIZATION, &bearer)]))
                .is_ok()
        );
        let wrong = headers(&[(header::AUTHORIZATION, "Bearer 0123456789abcdef0124")]);
        assert_eq!(guard.check_token(&wrong), Err("wrong token"));
        let cookie = format!("other=1; skillseg-token-8080={right}");
        assert!(
            guard
                .check_token(&headers(&[(header::COOKIE, &cookie)]))
                .is_ok()
        );
        let other_port = format!("skillseg-token-9090={right}");
        assert!(
            guard
                .check_token(&headers(&[(header::COOKIE, &other_port)]))
                .is_err()
        );
        let open = Guard::new("127.0.0.1:8080".parse().unwrap(), None).unwrap();
        assert!(open.check_token(&headers(&[])).is_ok());
        assert_eq!(open.url(Some("s1")), "http://127.0.0.1:8080/#s1");
        assert_eq!(
            guard.clone().with_https(true).url(None),
            format!("https://127.0.0.1:8080/?token={right}")
        );
        assert!(
            guard
                .with_https(true)
                .login_cookie(&Token::parse(right).unwrap())
                .ends_with("; Path=/; HttpOnly; SameSite=Strict; Secure")
        );
    }
}
