//! The HTTP/1.1 half of an MJPEG camera, without I/O: the camera's URL, the GET request, and
//! the response head (status line and header fields, RFC 7230 §3), checked for a
//! `multipart/x-mixed-replace` stream whose boundary [`super::multipart`] cuts.

use thiserror::Error;

/// The longest response head accepted (status line and header fields); RFC 7230 §3.2.5
/// leaves the limit to the recipient, 16 KiB is many times what a camera sends.
pub const MAX_HEAD_BYTES: usize = 16 * 1024;
/// The port of `http` URLs without one (RFC 7230 §2.7.1).
pub const DEFAULT_HTTP_PORT: u16 = 80;
/// The longest boundary RFC 2046 §5.1.1 allows (`boundary := 0*69<bchars> bcharsnospace`).
pub const MAX_BOUNDARY_CHARS: usize = 70;

#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum HttpError {
    #[error("camera URL {url:?}: expected http://host[:port]/path, {why}")]
    Url { url: String, why: &'static str },
    #[error("camera answered {got:?}: expected a status line `HTTP/1.x 200 OK`")]
    StatusLine { got: String },
    #[error("camera answered HTTP {code} {reason:?}: expected 200")]
    Status { code: u16, reason: String },
    #[error("camera's response head is over {MAX_HEAD_BYTES} bytes: expected a CRLF CRLF before")]
    HeadTooLong,
    #[error("camera's header line {line:?}: expected `Name: value` (RFC 7230 §3.2)")]
    HeaderLine { line: String },
    #[error("camera's response has no Content-Type: expected multipart/x-mixed-replace")]
    NoContentType,
    #[error("camera's Content-Type is {got:?}: expected multipart/x-mixed-replace; boundary=…")]
    ContentType { got: String },
    #[error("camera's Content-Type {got:?} has no boundary parameter (RFC 2046 §5.1.1)")]
    NoBoundary { got: String },
    #[error(
        "camera's boundary {got:?}: expected 1–70 of the RFC 2046 §5.1.1 bchars, not ending in a space"
    )]
    Boundary { got: String },
    #[error("camera's Transfer-Encoding is {got:?}: expected none or chunked")]
    TransferEncoding { got: String },
}

/// An `http://host[:port]/path` camera URL (RFC 7230 §2.7.1; no user info, no https).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CameraUrl {
    pub host: String,
    pub port: u16,
    /// Path and query, from its `/`.
    pub target: String,
}

impl CameraUrl {
    pub fn parse(url: &str) -> Result<Self, HttpError> {
        let bad = |why| HttpError::Url {
            url: url.to_owned(),
            why,
        };
        let rest = url
            .strip_prefix("http://")
            .ok_or_else(|| bad("the scheme must be http://"))?;
        let (authority, target) = match rest.find('/') {
            Some(i) => (rest.get(..i).unwrap_or(""), rest.get(i..).unwrap_or("/")),
            None => (rest, "/"),
        };
        if authority.contains('@') {
            return Err(bad("user:password@ in the URL is not supported"));
        }
        let (host, port) = match authority.rsplit_once(':') {
            // An IPv6 literal `[::1]` without a port has colons inside the brackets.
            Some((h, p)) if !p.contains(']') => (
                h,
                p.parse::<u16>()
                    .map_err(|_| bad("the port must be a number 0–65535"))?,
            ),
            _ => (authority, DEFAULT_HTTP_PORT),
        };
        if host.is_empty() {
            return Err(bad("the host is missing"));
        }
        Ok(Self {
            host: host.to_owned(),
            port,
            target: target.to_owned(),
        })
    }

    /// `host:port` to connect to (brackets of an IPv6 literal removed).
    pub fn socket_address(&self) -> String {
        let h = self.host.trim_start_matches('[').trim_end_matches(']');
        if h.contains(':') {
            format!("[{h}]:{}", self.port)
        } else {
            format!("{h}:{}", self.port)
        }
    }

    /// The GET request (RFC 7230 §3.1.1, §5.4: `Host` is required in HTTP/1.1).
    pub fn request(&self) -> Vec<u8> {
        let host = if self.port == DEFAULT_HTTP_PORT {
            self.host.clone()
        } else {
            format!("{}:{}", self.host, self.port)
        };
        format!(
            "GET {} HTTP/1.1\r\nHost: {host}\r\nUser-Agent: roadscan/{}\r\nAccept: multipart/x-mixed-replace, image/jpeg\r\nConnection: close\r\n\r\n",
            self.target,
            env!("CARGO_PKG_VERSION")
        )
        .into_bytes()
    }
}

/// The checked response head.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ResponseHead {
    /// The multipart boundary as the header gives it (quotes removed).
    pub boundary: String,
    /// `Transfer-Encoding: chunked`: the body comes in chunks (RFC 7230 §4.1).
    pub chunked: bool,
}

/// Where the head ends in `buf` (the index after CRLF CRLF, or LF LF from lax servers), or
/// `None` while it is incomplete.
pub fn head_end(buf: &[u8]) -> Option<usize> {
    let mut i = 0;
    while let Some(off) = buf.get(i..)?.iter().position(|&b| b == b'\n') {
        let lf = i + off;
        let next = buf.get(lf + 1..)?;
        if next.starts_with(b"\n") {
            return Some(lf + 2);
        }
        if next.starts_with(b"\r\n") {
            return Some(lf + 3);
        }
        if next.is_empty() {
            return None;
        }
        i = lf + 1;
    }
    None
}

/// The header fields of a head or a part's head: `(name, value)`, the value trimmed of
/// optional white space (RFC 7230 §3.2.4). Line ends may be CRLF or LF.
pub fn header_fields(text: &str) -> Result<Vec<(&str, &str)>, HttpError> {
    text.split('\n')
        .map(|l| l.strip_suffix('\r').unwrap_or(l))
        .filter(|l| !l.is_empty())
        .map(|l| {
            l.split_once(':')
                .filter(|(n, _)| !n.is_empty() && !n.contains([' ', '\t']))
                .map(|(n, v)| (n, v.trim_matches([' ', '\t'])))
                .ok_or_else(|| HttpError::HeaderLine { line: l.to_owned() })
        })
        .collect()
}

/// The value of header `name` (case-insensitive, RFC 7230 §3.2).
pub fn field<'a>(fields: &[(&str, &'a str)], name: &str) -> Option<&'a str> {
    fields
        .iter()
        .find(|(n, _)| n.eq_ignore_ascii_case(name))
        .map(|(_, v)| *v)
}

/// Checks the response head (`head`: the bytes up to and including the empty line).
pub fn parse_response_head(head: &[u8]) -> Result<ResponseHead, HttpError> {
    let text = String::from_utf8_lossy(head);
    let (status, rest) = text.split_once('\n').unwrap_or((&text, ""));
    let status = status.strip_suffix('\r').unwrap_or(status);
    let mut words = status.splitn(3, ' ');
    let version = words.next().unwrap_or("");
    let code = words.next().and_then(|c| c.parse::<u16>().ok());
    let reason = words.next().unwrap_or("").to_owned();
    let Some(code) = code.filter(|_| version.starts_with("HTTP/1.")) else {
        return Err(HttpError::StatusLine {
            got: status.chars().take(80).collect(),
        });
    };
    if code != 200 {
        return Err(HttpError::Status { code, reason });
    }
    let fields = header_fields(rest)?;
    let content_type = field(&fields, "Content-Type").ok_or(HttpError::NoContentType)?;
    let boundary = multipart_boundary(content_type)?;
    let chunked = match field(&fields, "Transfer-Encoding") {
        None => false,
        Some(t) if t.eq_ignore_ascii_case("chunked") => true,
        Some(t) if t.eq_ignore_ascii_case("identity") => false,
        Some(t) => return Err(HttpError::TransferEncoding { got: t.to_owned() }),
    };
    Ok(ResponseHead { boundary, chunked })
}

/// The `boundary` of a `multipart/x-mixed-replace` media type (RFC 2045 §5.1 syntax:
/// `type/subtype *(; attribute=value)`, a value a token or a quoted-string; names
/// case-insensitive), checked against RFC 2046 §5.1.1.
pub fn multipart_boundary(content_type: &str) -> Result<String, HttpError> {
    let mut parts = content_type.split(';');
    let media = parts.next().unwrap_or("").trim();
    if !media.eq_ignore_ascii_case("multipart/x-mixed-replace") {
        return Err(HttpError::ContentType {
            got: content_type.to_owned(),
        });
    }
    let boundary = parts
        .filter_map(|p| p.split_once('='))
        .find(|(k, _)| k.trim().eq_ignore_ascii_case("boundary"))
        .map(|(_, v)| v.trim())
        .ok_or_else(|| HttpError::NoBoundary {
            got: content_type.to_owned(),
        })?;
    let boundary = match boundary.strip_prefix('"') {
        Some(q) => q.strip_suffix('"').unwrap_or(q).replace("\\\"", "\""),
        None => boundary.to_owned(),
    };
    if valid_boundary(&boundary) {
        Ok(boundary)
    } else {
        Err(HttpError::Boundary { got: boundary })
    }
}

/// RFC 2046 §5.1.1: `bchars := bcharsnospace / " "`, `bcharsnospace := DIGIT / ALPHA / "'" /
/// "(" / ")" / "+" / "_" / "," / "-" / "." / "/" / ":" / "=" / "?"`, 1–70 of them, the last
/// not a space.
pub fn valid_boundary(b: &str) -> bool {
    let nospace = |c: char| c.is_ascii_alphanumeric() || "'()+_,-./:=?".contains(c);
    (1..=MAX_BOUNDARY_CHARS).contains(&b.len())
        && b.chars().all(|c| c == ' ' || nospace(c))
        && b.chars().last().is_some_and(nospace)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls_parse_and_name_what_is_wrong() {
        let u = CameraUrl::parse("http://10.0.0.9:8080/?action=stream").unwrap();
        assert_eq!(
            (u.host.as_str(), u.port, u.target.as_str()),
            ("10.0.0.9", 8080, "/?action=stream")
        );
        assert_eq!(u.socket_address(), "10.0.0.9:8080");
        let u = CameraUrl::parse("http://cam").unwrap();
        assert_eq!((u.port, u.target.as_str()), (80, "/"));
        assert_eq!(
            CameraUrl::parse("http://[::1]:81/m")
                .unwrap()
                .socket_address(),
            "[::1]:81"
        );
        for (bad, why) in [
            ("https://cam/", "scheme"),
            ("http://u:p@cam/", "user"),
            ("http://cam:99999/", "port"),
            ("http:///x", "host"),
        ] {
            let e = CameraUrl::parse(bad).unwrap_err().to_string();
            assert!(e.contains(why), "{bad}: {e}");
        }
        let req = String::from_utf8(u.request()).unwrap();
        assert!(req.starts_with("GET / HTTP/1.1\r\nHost: cam\r\n"), "{req}");
        assert!(req.ends_with("\r\n\r\n"));
    }

    #[test]
    fn boundaries_follow_rfc_2046() {
        let b = |ct| multipart_boundary(ct);
        assert_eq!(
            b("multipart/x-mixed-replace;boundary=boundarydonotcross").unwrap(),
            "boundarydonotcross"
        );
        assert_eq!(
            b("Multipart/X-Mixed-Replace; charset=x; BOUNDARY=\"my boundary\"").unwrap(),
            "my boundary"
        );
        assert_eq!(
            b("multipart/x-mixed-replace; boundary=--myboundary").unwrap(),
            "--myboundary"
        );
        assert!(matches!(
            b("image/jpeg"),
            Err(HttpError::ContentType { .. })
        ));
        assert!(matches!(
            b("multipart/x-mixed-replace"),
            Err(HttpError::NoBoundary { .. })
        ));
        assert!(matches!(
            b("multipart/x-mixed-replace; boundary=\"ends \""),
            Err(HttpError::Boundary { .. })
        ));
        assert!(matches!(
            b("multipart/x-mixed-replace; boundary=a*b"),
            Err(HttpError::Boundary { .. })
        ));
        assert!(!valid_boundary(&"x".repeat(71)));
        assert!(valid_boundary(&"x".repeat(70)));
    }

    #[test]
    fn response_heads_are_checked() {
        let ok = b"HTTP/1.0 200 OK\r\nContent-Type: multipart/x-mixed-replace;boundary=b\r\n\r\n";
        assert_eq!(head_end(ok), Some(ok.len()));
        assert_eq!(head_end(&ok[..ok.len() - 1]), None);
        assert_eq!(
            parse_response_head(ok).unwrap(),
            ResponseHead {
                boundary: "b".into(),
                chunked: false
            }
        );
        let e = parse_response_head(b"HTTP/1.1 401 Unauthorized\r\n\r\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "camera answered HTTP 401 \"Unauthorized\": expected 200"
        );
        let e = parse_response_head(b"RTSP/1.0 200 OK\r\n\r\n").unwrap_err();
        assert!(matches!(e, HttpError::StatusLine { .. }), "{e}");
        let e = parse_response_head(b"HTTP/1.1 200 OK\r\nContent-Type: image/jpeg\r\n\r\n")
            .unwrap_err();
        assert!(
            e.to_string().contains("expected multipart/x-mixed-replace"),
            "{e}"
        );
        let e = parse_response_head(b"HTTP/1.1 200 OK\r\nno colon\r\n\r\n").unwrap_err();
        assert!(matches!(e, HttpError::HeaderLine { .. }), "{e}");
        let lf = b"HTTP/1.1 200 OK\nTransfer-Encoding: chunked\ncontent-type: multipart/x-mixed-replace; boundary=\"x\"\n\n";
        assert_eq!(head_end(lf), Some(lf.len()));
        assert!(parse_response_head(lf).unwrap().chunked);
    }
}
