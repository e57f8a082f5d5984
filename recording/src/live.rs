//! `--live`: the recording's channels served on a local Foxglove WebSocket
//! (the `foxglove` crate's server, on its own threads), with the feature
//! `live`. Without it, [`Live::start`] says how to get it.

/// Where a live view listens by default.
pub const DEFAULT_PORT: u16 = 8765;

#[cfg(feature = "live")]
mod imp {
    use std::collections::HashMap;
    use std::sync::Arc;

    use foxglove::{Context, PartialMetadata, RawChannel, Schema, WebSocketServerHandle};

    use crate::RecordError;

    /// A running live view and its channels.
    pub struct Live {
        ctx: Arc<Context>,
        server: Option<WebSocketServerHandle>,
        channels: HashMap<String, Arc<RawChannel>>,
        url: String,
    }

    impl Live {
        /// Serves on `127.0.0.1:port`.
        pub fn start(port: u16) -> Result<Self, RecordError> {
            let ctx = Context::new();
            let server = foxglove::WebSocketServer::new()
                .name("legservo")
                .bind("127.0.0.1", port)
                .context(&ctx)
                .start_blocking()
                .map_err(|e| RecordError::Live { message: format!("cannot serve on 127.0.0.1:{port}: {e}") })?;
            let url = format!("ws://127.0.0.1:{}", server.port());
            Ok(Self { ctx, server: Some(server), channels: HashMap::new(), url })
        }

        /// The address a viewer connects to.
        pub fn url(&self) -> &str {
            &self.url
        }

        /// Blocks until a viewer is connected (polling every 100 ms).
        pub fn wait_for_viewer(&self) {
            while self.server.as_ref().is_some_and(|s| s.client_count() == 0) {
                std::thread::sleep(std::time::Duration::from_millis(100));
            }
        }

        /// Sends one message on `topic` (its channel advertised on first use).
        pub fn log(&mut self, topic: &str, schema: (&str, &str, &[u8]), encoding: &str, log_ns: u64, data: &[u8]) {
            if !self.channels.contains_key(topic) {
                let built = self
                    .ctx
                    .channel_builder(topic)
                    .message_encoding(encoding)
                    .schema(Schema::new(schema.0, schema.1, schema.2.to_vec()))
                    .build_raw();
                match built {
                    Ok(c) => {
                        self.channels.insert(topic.to_string(), c);
                    }
                    Err(_) => return, // a channel the viewer cannot have; the file still gets it
                }
            }
            if let Some(c) = self.channels.get(topic) {
                c.log_with_meta(data, PartialMetadata { log_time: Some(log_ns) });
            }
            if let Some(server) = &self.server {
                server.broadcast_time(log_ns);
            }
        }
    }

    impl Drop for Live {
        fn drop(&mut self) {
            if let Some(server) = self.server.take() {
                let _ = server.stop();
            }
        }
    }
}

#[cfg(not(feature = "live"))]
mod imp {
    use crate::RecordError;

    /// This build has no live view.
    pub enum Live {}

    impl Live {
        pub fn start(_port: u16) -> Result<Self, RecordError> {
            Err(RecordError::Live {
                message: "this build has no live view: build with the `live` feature \
                          (`cargo run --release --features live -- run … --live`)"
                    .into(),
            })
        }

        pub fn url(&self) -> &str {
            match *self {}
        }

        pub fn wait_for_viewer(&self) {
            match *self {}
        }

        pub fn log(&mut self, _topic: &str, _schema: (&str, &str, &[u8]), _encoding: &str, _log_ns: u64, _data: &[u8]) {
            match *self {}
        }
    }
}

pub use imp::Live;

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(not(feature = "live"))]
    #[test]
    fn without_the_feature_the_error_says_how_to_get_it() {
        let e = Live::start(DEFAULT_PORT).map(|_| ()).unwrap_err();
        assert!(e.to_string().contains("--features live"), "{e}");
    }

    #[cfg(feature = "live")]
    #[test]
    fn a_live_view_listens_on_the_loopback_and_takes_messages() {
        let mut live = Live::start(0).expect("serves on an ephemeral port");
        let port: u16 = live.url().rsplit(':').next().and_then(|p| p.parse().ok()).expect("a port in the url");
        assert!(live.url().starts_with("ws://127.0.0.1:") && port != 0, "{}", live.url());
        let stream = std::net::TcpStream::connect(("127.0.0.1", port)).expect("the server accepts a connection");
        drop(stream);
        live.log("/t", ("test.T", "jsonschema", br#"{"type":"object"}"#), "json", 1, br#"{"a":1}"#);
        drop(live);
        // stopped: nothing listens any more
        std::thread::sleep(std::time::Duration::from_millis(100));
        assert!(std::net::TcpStream::connect(("127.0.0.1", port)).is_err());
    }
}
