//! The live view's older subprotocol: `foxglove.websocket.v1`, which Lichtblick, the npm
//! `@foxglove/ws-protocol` client and the foxglove_bridge-era tools still offer, bridged to
//! the SDK's `foxglove.sdk.v1`.
//!
//! The two are one protocol under two names (Foxglove's own word on it), but the SDK's
//! server accepts only the new name and answers the old with HTTP 400. So the view listens
//! here, in front of the SDK's server on a loopback port: a connection's opening handshake
//! is read, an offer of the old name is renamed to the new one on its way in and the
//! server's choice renamed back on its way out, and from then on the bytes pass through
//! untouched. A client offering `foxglove.sdk.v1` goes through unchanged.

use std::net::SocketAddr;
use std::time::Duration;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};

/// The name the SDK's server accepts.
pub const SDK: &str = "foxglove.sdk.v1";
/// The older name of the same protocol.
pub const WEBSOCKET_V1: &str = "foxglove.websocket.v1";

/// Longest handshake head read: far above any browser's.
const MAX_HEAD: usize = 64 * 1024;

/// How long a connection may take to send its handshake (and the server to answer).
const HANDSHAKE: Duration = Duration::from_secs(5);

/// The pause after a failed accept (out of descriptors, say), so the view does not spin.
const ACCEPT_BACKOFF: Duration = Duration::from_millis(100);

/// Serves `listener`'s connections, each bridged to the SDK's server at `server`, until
/// the task is dropped.
pub async fn bridge(listener: TcpListener, server: SocketAddr) {
    loop {
        let Ok((client, _)) = listener.accept().await else {
            tokio::time::sleep(ACCEPT_BACKOFF).await;
            continue;
        };
        tokio::spawn(async move {
            if let Err(e) = connect(client, server).await {
                tracing::debug!("live view connection ended: {e}");
            }
        });
    }
}

async fn connect(mut client: TcpStream, server: SocketAddr) -> std::io::Result<()> {
    let (head, rest) = timed(read_head(&mut client)).await?;
    let (head, renamed) = rename_offer(&head);
    let mut upstream = TcpStream::connect(server).await?;
    upstream.write_all(head.as_bytes()).await?;
    upstream.write_all(&rest).await?;
    let (answer, rest) = timed(read_head(&mut upstream)).await?;
    let answer = match renamed {
        true => rename_choice(&answer),
        false => answer,
    };
    client.write_all(answer.as_bytes()).await?;
    client.write_all(&rest).await?;
    tokio::io::copy_bidirectional(&mut client, &mut upstream).await?;
    Ok(())
}

/// `reading`, given up after [`HANDSHAKE`].
async fn timed<T>(
    reading: impl std::future::Future<Output = std::io::Result<T>>,
) -> std::io::Result<T> {
    tokio::time::timeout(HANDSHAKE, reading)
        .await
        .unwrap_or_else(|_| Err(std::io::ErrorKind::TimedOut.into()))
}

/// An HTTP head up to its blank line, and what was read past it.
async fn read_head(stream: &mut TcpStream) -> std::io::Result<(String, Vec<u8>)> {
    let mut buffer = Vec::new();
    let mut chunk = [0u8; 4096];
    loop {
        if let Some(end) = buffer.windows(4).position(|w| w == b"\r\n\r\n") {
            let rest = buffer.split_off(end + 4);
            let head = String::from_utf8(buffer)
                .map_err(|_| std::io::Error::other("a handshake that is not text"))?;
            return Ok((head, rest));
        }
        if buffer.len() > MAX_HEAD {
            return Err(std::io::Error::other("a handshake head past 64 KiB"));
        }
        let read = stream.read(&mut chunk).await?;
        if read == 0 {
            return Err(std::io::ErrorKind::UnexpectedEof.into());
        }
        buffer.extend_from_slice(&chunk[..read]);
    }
}

/// The `Sec-WebSocket-Protocol` header's line in `head`, if any, and its value.
fn protocol_header(head: &str) -> Option<(&str, &str)> {
    head.split("\r\n").find_map(|line| {
        let (name, value) = line.split_once(':')?;
        name.trim()
            .eq_ignore_ascii_case("sec-websocket-protocol")
            .then_some((line, value.trim()))
    })
}

/// A request offering the older name, offering the SDK's instead; and whether it did.
fn rename_offer(head: &str) -> (String, bool) {
    let Some((line, value)) = protocol_header(head) else {
        return (head.to_owned(), false);
    };
    let offered: Vec<&str> = value.split(',').map(str::trim).collect();
    if !offered.contains(&WEBSOCKET_V1) || offered.iter().any(|p| p.starts_with(SDK)) {
        return (head.to_owned(), false);
    }
    let renamed: Vec<&str> = offered
        .iter()
        .map(|p| if *p == WEBSOCKET_V1 { SDK } else { p })
        .collect();
    let line_now = format!("Sec-WebSocket-Protocol: {}", renamed.join(", "));
    (head.replacen(line, &line_now, 1), true)
}

/// A server's answer choosing the SDK's name, choosing the older one instead.
fn rename_choice(head: &str) -> String {
    match protocol_header(head) {
        Some((line, SDK)) => {
            head.replacen(line, &format!("Sec-WebSocket-Protocol: {WEBSOCKET_V1}"), 1)
        }
        _ => head.to_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_older_name_is_renamed_both_ways_and_the_new_passes() {
        let request =
            "GET / HTTP/1.1\r\nHost: x\r\nsec-websocket-protocol: foxglove.websocket.v1\r\n\r\n";
        let (renamed, did) = rename_offer(request);
        assert!(did);
        assert!(
            renamed.contains("\r\nSec-WebSocket-Protocol: foxglove.sdk.v1\r\n"),
            "{renamed}"
        );
        let answer =
            "HTTP/1.1 101 Switching Protocols\r\nSec-WebSocket-Protocol: foxglove.sdk.v1\r\n\r\n";
        assert!(
            rename_choice(answer).contains("Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n")
        );
        for untouched in [
            "GET / HTTP/1.1\r\nSec-WebSocket-Protocol: foxglove.sdk.v1, foxglove.websocket.v1\r\n\r\n",
            "GET / HTTP/1.1\r\nSec-WebSocket-Protocol: something.else\r\n\r\n",
            "GET / HTTP/1.1\r\nHost: x\r\n\r\n",
        ] {
            assert_eq!(rename_offer(untouched), (untouched.to_owned(), false));
        }
    }
}
