//! The error families of this crate: decoding an untrusted sample, setting up
//! and tearing down a run, building a service, using a port.

use std::path::PathBuf;

use thiserror::Error;

/// A received sample that must not reach a stage: the sender is buggy, has
/// another layout, or the memory is garbage.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DecodeError {
    #[error("{field}[{index}] is {value}, not a finite number")]
    NonFinite { field: &'static str, index: usize, value: f64 },
    #[error("{field}[{index}] is {value} but lies past the used count and must be 0")]
    UnusedSlotNotZero { field: &'static str, index: usize, value: f64 },
    #[error("leg {leg}: {field}[{index}] is {value}, not a finite number")]
    NonFiniteLeg { leg: usize, field: &'static str, index: usize, value: f64 },
    #[error("legs[{index}] lies past the used leg count and must be all zeros")]
    UnusedLegNotZero { index: usize },
    #[error("windows.count is {count}, at most {max} windows fit a sample")]
    TooManyWindows { count: u32, max: usize },
    #[error("a window's corners {corners:?} (1/256 px) lie more than twice the largest image side off the image")]
    WindowCorner { corners: [i32; 8] },
    #[error("{field} is {found}, the receiving stage holds exactly {expected}")]
    WrongCount { field: &'static str, expected: usize, found: u32 },
    #[error("{field} is {value}, a flag must be 0 or 1")]
    BadFlag { field: &'static str, value: u32 },
    #[error("leg {leg}: direction u has norm {norm}, a Plücker direction must be a unit vector")]
    NotUnitDirection { leg: usize, norm: f64 },
    #[error("leg {leg}: u · h = {dot}, a Plücker line has a moment orthogonal to its direction")]
    NotPlucker { leg: usize, dot: f64 },
    #[error("leg {leg}: edge {edge} has |(ℓ₀, ℓ₁)| = {norm}, a pixel line must be normalised")]
    NotNormalisedEdge { leg: usize, edge: usize, norm: f64 },
    #[error("leg {leg}: residual {residual_px} px of a valid fit must be finite and not negative")]
    BadResidual { leg: usize, residual_px: f64 },
    #[error("{end_field} ({end_ns} ns) lies before {start_field} ({start_ns} ns)")]
    TimeOrder { start_field: &'static str, start_ns: u64, end_field: &'static str, end_ns: u64 },
    #[error("frame of {width}×{height} px with a {payload_len}-byte payload: sides must be 2..={max_side} and the payload width × height bytes")]
    ImageSize { width: u32, height: u32, payload_len: usize, max_side: u32 },
    #[error("stage id {value} names no stage")]
    UnknownStage { value: u32 },
    #[error("{name} is {expected} bytes, this one has {found}")]
    ByteLength { name: &'static str, expected: usize, found: usize },
    #[error("{topic} sample of robot id {found}, this run's robot has id {expected}")]
    WrongRobot { topic: &'static str, expected: u32, found: u32 },
}

/// Setting up a run's configuration or tearing it down.
#[derive(Debug, Error)]
pub enum RunError {
    #[error("run name {name:?}: {reason}")]
    BadName { name: String, reason: &'static str },
    #[error("run {name:?}: iceoryx2 rejects {what} {value:?}")]
    BadConfigValue { name: String, what: &'static str, value: String },
    #[error("node name {node:?} of run {run:?} is not valid for iceoryx2")]
    BadNodeName { run: String, node: String },
    #[error("node {node:?} of run {run:?} cannot be created: {source}")]
    NodeCreation {
        run: String,
        node: String,
        #[source]
        source: iceoryx2::node::NodeCreationFailure,
    },
    #[error("run {run:?}: listing the nodes under {root} failed: {source}")]
    NodeList {
        run: String,
        root: PathBuf,
        #[source]
        source: iceoryx2::node::NodeListFailure,
    },
    #[error("run {run:?} still has {alive} live node(s) (pids {pids:?}); stop them before teardown")]
    NodesAlive { run: String, alive: usize, pids: Vec<u32> },
    #[error("run {run:?}: cannot take other users' access off {path}: {source}")]
    Restrict {
        run: String,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("run {run:?}: removing {path} failed: {source}")]
    Remove {
        run: String,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// Building one of the run's services.
#[derive(Debug, Error)]
pub enum ServiceError {
    #[error("service name {name:?} is not valid for iceoryx2: {source}")]
    BadName {
        name: String,
        #[source]
        source: iceoryx2::service::service_name::ServiceNameError,
    },
    #[error("publish-subscribe service {name:?} cannot be opened or created: {source}")]
    PublishSubscribe {
        name: String,
        #[source]
        source: iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenOrCreateError,
    },
    #[error("event service {name:?} cannot be opened or created: {source}")]
    Event {
        name: String,
        #[source]
        source: iceoryx2::service::builder::event::EventOpenOrCreateError,
    },
}

/// Creating or using a port of a service.
#[derive(Debug, Error)]
pub enum PortError {
    #[error("{topic}: cannot create the {port}: {reason}")]
    Create { topic: &'static str, port: &'static str, reason: String },
    #[error("{topic}: cannot loan a sample: {source}")]
    Loan {
        topic: &'static str,
        #[source]
        source: iceoryx2::port::LoanError,
    },
    #[error("{topic}: cannot send: {source}")]
    Send {
        topic: &'static str,
        #[source]
        source: iceoryx2::port::SendError,
    },
    #[error("{topic}: cannot notify the listeners: {source}")]
    Notify {
        topic: &'static str,
        #[source]
        source: iceoryx2::port::notifier::NotifierNotifyError,
    },
    #[error("{topic}: cannot receive: {source}")]
    Receive {
        topic: &'static str,
        #[source]
        source: iceoryx2::port::ReceiveError,
    },
    #[error("{topic}: cannot drain the listener: {source}")]
    Listen {
        topic: &'static str,
        #[source]
        source: iceoryx2::port::listener::ListenerWaitError,
    },
    #[error("{topic}: frame payload of {len} bytes exceeds the publisher's {max} bytes")]
    FrameTooLarge { topic: &'static str, len: usize, max: usize },
}
