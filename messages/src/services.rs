//! The one place where the run's services are built, so every opener asks
//! for the same settings (iceoryx2 refuses an opener whose settings differ
//! from the creator's).
//!
//! Every topic is a publish-subscribe service plus an event service of the
//! same name (publish-subscribe wakes no one): [`Sender::send`] sends, then
//! notifies; a consumer attaches [`Receiver::listener`] to a `WaitSet` and,
//! once woken, calls [`Receiver::take_newest`], which drains the listener
//! (or the WaitSet fires again at once) and returns the newest sample.
//!
//! Settings, all topics: safe overflow on (a stopped or killed subscriber
//! never blocks a publisher), subscriber buffer 1 (a slow consumer gets the
//! newest sample, never a backlog; only the supervisor's recording
//! subscribers, [`Channel::recording_receiver`], hold up to
//! [`RECORDING_BUFFER`] samples of the small topics and
//! [`FRAME_RECORDING_BUFFER`] frames, so a recording misses none between
//! two of its wake-ups), history 1 (a late joiner gets the last
//! sample once the publisher next sends), two borrowed samples per
//! subscriber (one held by the stage while `take_newest` fetches the next). The image topic allows only [`FRAME_MAX_SUBSCRIBERS`]
//! subscribers: its data segment grows with each. Names are
//! `legservo/<run>/<topic>`.

use core::fmt::Debug;

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::service::builder::publish_subscribe::Builder as PubSubBuilder;
use iceoryx2::service::port_factory::{event, publish_subscribe};

use crate::{
    CommandSample, EdgesSample, FrameHeader, FrameInfo, HeartbeatSample, Ipc, LinesSample, PortError, Run,
    ServiceError, StateSample,
};

/// Subscribers the image topic admits (the estimator and one recorder).
pub const FRAME_MAX_SUBSCRIBERS: usize = 2;
/// Nodes (processes, roughly) that may open one service.
pub const MAX_NODES_PER_SERVICE: usize = 8;

/// The topics of the loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Topic {
    State,
    Frame,
    /// Exact edges per leg (`ideal`, `thesis-rounding`): the frame topic's stand-in without an image.
    Edges,
    Lines,
    Command,
    Heartbeat,
    /// The windows the estimator asks the camera to read out next.
    Windows,
    /// The supervisor's own heartbeat, which lets the plant move or orders
    /// it to hold: one publisher, so no other process can send it (nor
    /// crowd it out of the plant's buffer, as a flood of the shared
    /// heartbeat topic could).
    Beacon,
}

/// What a service admits: fixed per topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct ServiceSpec {
    pub label: &'static str,
    pub max_publishers: usize,
    pub max_subscribers: usize,
    /// The largest subscriber buffer ([`FRAME_RECORDING_BUFFER`] for the
    /// frames: each buffered frame is a frame of shared memory).
    pub max_buffer: usize,
}

/// The frames the supervisor's recording subscriber holds between two of
/// its reads (the stages' subscribers hold one): at a few hundred frames a
/// second, a recording misses none while the supervisor is busy for up to
/// about 10 ms.
pub const FRAME_RECORDING_BUFFER: usize = 4;

/// The buffer of the supervisor's recording subscribers on every topic but
/// the frames (samples of a few hundred bytes): a quarter second at 1 kHz.
pub const RECORDING_BUFFER: usize = 256;

impl Topic {
    pub fn label(self) -> &'static str {
        self.spec().label
    }

    pub(crate) fn spec(self) -> ServiceSpec {
        let (label, max_publishers, max_subscribers) = match self {
            Self::State => ("state", 1, 4),
            Self::Frame => ("frame", 1, FRAME_MAX_SUBSCRIBERS),
            Self::Edges => ("edges", 1, 2),
            Self::Lines => ("lines", 1, 3),
            Self::Command => ("command", 1, 3),
            Self::Heartbeat => ("heartbeat", 6, 2),
            Self::Beacon => ("beacon", 1, 2),
            Self::Windows => ("windows", 1, 2),
        };
        let max_buffer = if self == Self::Frame { FRAME_RECORDING_BUFFER } else { RECORDING_BUFFER };
        ServiceSpec { label, max_publishers, max_subscribers, max_buffer }
    }
}

/// A fixed-size sample type and the topic that carries it.
pub trait TopicSample: Debug + Copy + ZeroCopySend + 'static {
    const TOPIC: Topic;
}

impl TopicSample for StateSample {
    const TOPIC: Topic = Topic::State;
}
impl TopicSample for EdgesSample {
    const TOPIC: Topic = Topic::Edges;
}
impl TopicSample for LinesSample {
    const TOPIC: Topic = Topic::Lines;
}
impl TopicSample for CommandSample {
    const TOPIC: Topic = Topic::Command;
}
impl TopicSample for HeartbeatSample {
    const TOPIC: Topic = Topic::Heartbeat;
}
impl TopicSample for crate::WindowsSample {
    const TOPIC: Topic = Topic::Windows;
}

/// One opened topic: its publish-subscribe and event services.
#[derive(Debug)]
pub struct Channel<P: Debug + IceoryxSend + ?Sized + 'static, H: Debug + ZeroCopySend = ()> {
    label: &'static str,
    data: publish_subscribe::PortFactory<Ipc, P, H>,
    event: event::PortFactory<Ipc>,
}

/// Opens (or creates) the topic of sample type `T` in `run`.
pub fn open<T: TopicSample>(node: &Node<Ipc>, run: &Run) -> Result<Channel<T>, ServiceError> {
    open_fixed::<T>(node, run, T::TOPIC.spec())
}

/// Opens (or creates) the supervisor's beacon topic ([`Topic::Beacon`]).
pub fn open_beacon(node: &Node<Ipc>, run: &Run) -> Result<Channel<HeartbeatSample>, ServiceError> {
    open_fixed::<HeartbeatSample>(node, run, Topic::Beacon.spec())
}

/// Opens (or creates) the image topic: `[u8]` payload with a [`FrameHeader`].
pub fn open_frames(node: &Node<Ipc>, run: &Run) -> Result<Channel<[u8], FrameHeader>, ServiceError> {
    open_slices(node, run, Topic::Frame.spec())
}

pub(crate) fn open_fixed<T: Debug + Copy + ZeroCopySend + 'static>(
    node: &Node<Ipc>,
    run: &Run,
    spec: ServiceSpec,
) -> Result<Channel<T>, ServiceError> {
    let name = service_name(run, spec.label)?;
    let data = configure(node.service_builder(&name).publish_subscribe::<T>(), spec)
        .open_or_create()
        .map_err(|source| ServiceError::PublishSubscribe { name: name.to_string(), source })?;
    Ok(Channel { label: spec.label, data, event: open_event(node, &name, spec)? })
}

pub(crate) fn open_slices<H: Debug + ZeroCopySend>(
    node: &Node<Ipc>,
    run: &Run,
    spec: ServiceSpec,
) -> Result<Channel<[u8], H>, ServiceError> {
    let name = service_name(run, spec.label)?;
    let data = configure(node.service_builder(&name).publish_subscribe::<[u8]>().user_header::<H>(), spec)
        .open_or_create()
        .map_err(|source| ServiceError::PublishSubscribe { name: name.to_string(), source })?;
    Ok(Channel { label: spec.label, data, event: open_event(node, &name, spec)? })
}

/// The settings every opener of every topic uses.
fn configure<P: Debug + IceoryxSend + ?Sized, H: Debug + ZeroCopySend>(
    builder: PubSubBuilder<P, H, Ipc>,
    spec: ServiceSpec,
) -> PubSubBuilder<P, H, Ipc> {
    builder
        .enable_safe_overflow(true)
        .subscriber_max_buffer_size(spec.max_buffer)
        .history_size(1)
        .subscriber_max_borrowed_samples(2)
        .max_publishers(spec.max_publishers)
        .max_subscribers(spec.max_subscribers)
        .max_nodes(MAX_NODES_PER_SERVICE)
}

fn open_event(
    node: &Node<Ipc>,
    name: &ServiceName,
    spec: ServiceSpec,
) -> Result<event::PortFactory<Ipc>, ServiceError> {
    node.service_builder(name)
        .event()
        .max_notifiers(spec.max_publishers)
        .max_listeners(spec.max_subscribers)
        .max_nodes(MAX_NODES_PER_SERVICE)
        .open_or_create()
        .map_err(|source| ServiceError::Event { name: name.to_string(), source })
}

fn service_name(run: &Run, label: &str) -> Result<ServiceName, ServiceError> {
    let name = format!("legservo/{}/{label}", run.name().as_str());
    ServiceName::new(&name).map_err(|source| ServiceError::BadName { name, source })
}

impl<P: Debug + IceoryxSend + ?Sized + 'static, H: Debug + ZeroCopySend> Channel<P, H> {
    fn port_error(&self, port: &'static str, reason: impl core::fmt::Display) -> PortError {
        PortError::Create { topic: self.label, port, reason: reason.to_string() }
    }

    fn notifier(&self) -> Result<Notifier<Ipc>, PortError> {
        self.event.notifier_builder().create().map_err(|e| self.port_error("notifier", e))
    }

    fn listener(&self) -> Result<Listener<Ipc>, PortError> {
        self.event.listener_builder().create().map_err(|e| self.port_error("listener", e))
    }

    /// A subscriber with the newest-sample settings and its listener.
    pub fn receiver(&self) -> Result<Receiver<P, H>, PortError> {
        self.receiver_with(1)
    }

    /// A subscriber that keeps every sample up to the topic's largest
    /// buffer between two reads (the supervisor's recorder).
    pub fn recording_receiver(&self) -> Result<Receiver<P, H>, PortError> {
        self.receiver_with(self.data.static_config().subscriber_max_buffer_size())
    }

    fn receiver_with(&self, buffer: usize) -> Result<Receiver<P, H>, PortError> {
        let subscriber = self
            .data
            .subscriber_builder()
            .buffer_size(buffer.max(1))
            .history_request(1)
            .create()
            .map_err(|e| self.port_error("subscriber", e))?;
        Ok(Receiver { label: self.label, subscriber, listener: self.listener()? })
    }
}

impl<T: Debug + Copy + ZeroCopySend + 'static> Channel<T> {
    /// A publisher and its notifier.
    pub fn sender(&self) -> Result<Sender<T>, PortError> {
        let publisher = self.data.publisher_builder().create().map_err(|e| self.port_error("publisher", e))?;
        Ok(Sender { label: self.label, publisher, notifier: self.notifier()? })
    }
}

impl<H: Debug + ZeroCopySend> Channel<[u8], H> {
    /// A publisher of payloads up to `max_len` bytes, and its notifier.
    pub fn sender(&self, max_len: usize) -> Result<Sender<[u8], H>, PortError> {
        let publisher = self
            .data
            .publisher_builder()
            .initial_max_slice_len(max_len)
            .max_loaned_samples(1)
            .create()
            .map_err(|e| self.port_error("publisher", e))?;
        Ok(Sender { label: self.label, publisher, notifier: self.notifier()? })
    }
}

/// Publishing end of a topic: a publisher and the notifier that wakes its readers.
#[derive(Debug)]
pub struct Sender<P: Debug + IceoryxSend + ?Sized + 'static, H: Debug + ZeroCopySend = ()> {
    label: &'static str,
    publisher: Publisher<Ipc, P, H>,
    notifier: Notifier<Ipc>,
}

impl<P: Debug + IceoryxSend + ?Sized + 'static, H: Debug + ZeroCopySend> Sender<P, H> {
    /// The raw publisher, for writing straight into a loan.
    pub fn publisher(&self) -> &Publisher<Ipc, P, H> {
        &self.publisher
    }

    /// Wakes the listeners (after a send through [`Sender::publisher`]).
    pub fn notify(&self) -> Result<(), PortError> {
        self.notifier.notify().map(drop).map_err(|source| PortError::Notify { topic: self.label, source })
    }
}

impl<T: Debug + Copy + ZeroCopySend + 'static> Sender<T> {
    /// Sends `value` and wakes the listeners; returns the subscribers reached.
    pub fn send(&self, value: T) -> Result<usize, PortError> {
        let loan = self.publisher.loan_uninit().map_err(|source| PortError::Loan { topic: self.label, source })?;
        let reached =
            loan.write_payload(value).send().map_err(|source| PortError::Send { topic: self.label, source })?;
        self.notify()?;
        Ok(reached)
    }
}

impl Sender<[u8], FrameHeader> {
    /// Copies `pixels` into a loan, sends it with `info` as header and wakes
    /// the listeners. (A renderer can instead write into a loan of
    /// [`Sender::publisher`] and call [`Sender::notify`].)
    pub fn send_frame(&self, info: &FrameInfo, pixels: &[u8]) -> Result<usize, PortError> {
        let max = self.publisher.initial_max_slice_len();
        if pixels.len() > max {
            return Err(PortError::FrameTooLarge { topic: self.label, len: pixels.len(), max });
        }
        let mut loan = self
            .publisher
            .loan_slice_uninit(pixels.len())
            .map_err(|source| PortError::Loan { topic: self.label, source })?;
        *loan.user_header_mut() = FrameHeader::from(info);
        let reached =
            loan.write_from_slice(pixels).send().map_err(|source| PortError::Send { topic: self.label, source })?;
        self.notify()?;
        Ok(reached)
    }
}

/// Receiving end of a topic: a subscriber with buffer 1 and its listener.
#[derive(Debug)]
pub struct Receiver<P: Debug + IceoryxSend + ?Sized + 'static, H: Debug + ZeroCopySend = ()> {
    label: &'static str,
    subscriber: Subscriber<Ipc, P, H>,
    listener: Listener<Ipc>,
}

impl<P: Debug + IceoryxSend + ?Sized + 'static, H: Debug + ZeroCopySend> Receiver<P, H> {
    /// Attach this to a `WaitSet` (`attach_notification` or `attach_deadline`).
    pub fn listener(&self) -> &Listener<Ipc> {
        &self.listener
    }

    /// Consumes the pending notifications; returns how many there were.
    pub fn drain_events(&self) -> Result<u64, PortError> {
        self.listener.try_wait(|_| {}).map_err(|source| PortError::Listen { topic: self.label, source })
    }
}

impl<T: Debug + Copy + ZeroCopySend + 'static> Receiver<T> {
    /// Drains the notifications, then returns the newest sample, if any (older ones are released).
    pub fn take_newest(&self) -> Result<Option<Sample<Ipc, T, ()>>, PortError> {
        self.drain_events()?;
        let mut newest = None;
        while let Some(s) =
            self.subscriber.receive().map_err(|source| PortError::Receive { topic: self.label, source })?
        {
            newest = Some(s);
        }
        Ok(newest)
    }

    /// Drains the notifications, then hands every pending sample to `each`,
    /// in the order received (with buffer 1, the newest of each publisher:
    /// the way to read a topic with several publishers, such as the
    /// heartbeats, without losing one publisher's sample behind another's).
    /// Returns how many there were.
    pub fn take_each(&self, mut each: impl FnMut(&T)) -> Result<usize, PortError> {
        self.drain_events()?;
        let mut count = 0;
        while let Some(s) =
            self.subscriber.receive().map_err(|source| PortError::Receive { topic: self.label, source })?
        {
            each(s.payload());
            count += 1;
        }
        Ok(count)
    }
}

impl<H: Debug + ZeroCopySend> Receiver<[u8], H> {
    /// Drains the notifications, then returns the newest payload, if any.
    pub fn take_newest(&self) -> Result<Option<Sample<Ipc, [u8], H>>, PortError> {
        self.drain_events()?;
        let mut newest = None;
        while let Some(s) =
            self.subscriber.receive().map_err(|source| PortError::Receive { topic: self.label, source })?
        {
            newest = Some(s);
        }
        Ok(newest)
    }

    /// Drains the notifications, then hands every pending sample (header
    /// and payload) to `each`, in the order received; returns how many.
    pub fn take_each_slice(&self, mut each: impl FnMut(&H, &[u8])) -> Result<usize, PortError> {
        self.drain_events()?;
        let mut count = 0;
        while let Some(s) =
            self.subscriber.receive().map_err(|source| PortError::Receive { topic: self.label, source })?
        {
            each(s.user_header(), s.payload());
            count += 1;
        }
        Ok(count)
    }
}
