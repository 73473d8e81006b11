//! Framed TCP to SUMO. A message is a 4-byte big-endian length that counts itself, then its
//! commands; this module knows nothing of the commands. One round trip per message: write
//! it, then read exactly one reply, within a time limit, of bounded size.

use std::net::SocketAddr;
use std::time::Duration;

use bytes::{Bytes, BytesMut};
use futures_util::{SinkExt, StreamExt};
use tokio::net::TcpStream;
use tokio_util::codec::{Framed, LengthDelimitedCodec};

use super::error::FatalError;

/// The largest reply accepted (a context subscription over thousands of vehicles is a few
/// MB); a larger length prefix is a protocol violation, not an allocation.
pub const MAX_MESSAGE_BYTES: usize = 64 << 20;

pub struct Connection {
    framed: Framed<TcpStream, LengthDelimitedCodec>,
    peer: SocketAddr,
    timeout: Duration,
}

impl Connection {
    pub fn new(stream: TcpStream, timeout: Duration) -> Result<Connection, FatalError> {
        let peer = stream.peer_addr().map_err(|source| FatalError::Io { peer: None, source })?;
        // Every message waits for its reply: Nagle's algorithm would only add latency.
        stream.set_nodelay(true).map_err(|source| FatalError::Io { peer: Some(peer), source })?;
        let codec = LengthDelimitedCodec::builder()
            .big_endian()
            .length_field_length(4)
            .length_adjustment(-4)
            .max_frame_length(MAX_MESSAGE_BYTES)
            .new_codec();
        Ok(Connection { framed: Framed::new(stream, codec), peer, timeout })
    }

    pub fn peer(&self) -> SocketAddr {
        self.peer
    }

    pub fn set_timeout(&mut self, timeout: Duration) {
        self.timeout = timeout;
    }

    /// Sends one message (its commands, without the length prefix) and returns the reply's
    /// commands.
    pub async fn round_trip(&mut self, message: Bytes) -> Result<BytesMut, FatalError> {
        let peer = Some(self.peer);
        let exchange = async {
            self.framed.send(message).await.map_err(|source| FatalError::Io { peer, source })?;
            match self.framed.next().await {
                Some(Ok(reply)) => Ok(reply),
                // The codec reports a length prefix that is too large (InvalidData) or smaller
                // than itself (InvalidInput): the peer broke the framing, the socket is fine.
                Some(Err(source))
                    if matches!(
                        source.kind(),
                        std::io::ErrorKind::InvalidData | std::io::ErrorKind::InvalidInput
                    ) =>
                {
                    Err(FatalError::Protocol {
                        peer,
                        detail: format!("unreadable reply frame: {source}"),
                    })
                }
                Some(Err(source)) => Err(FatalError::Io { peer, source }),
                None => Err(FatalError::Closed { peer }),
            }
        };
        tokio::time::timeout(self.timeout, exchange)
            .await
            .map_err(|_| FatalError::Timeout { peer, timeout: self.timeout })?
    }
}
