//! Byte payloads of a size chosen at run time, written and read in place in shared memory: the
//! publisher loans a chunk of the payload segment and the caller fills it there, the subscriber
//! hands the caller the received chunk itself. Nothing is copied on either side. The runtime's
//! frames are fixed-size structs ([`crate::Publisher`]); these ports serve `pfnav bench`'s
//! transport by size (568 B to 1 MiB). QoS: that of every topic ([`crate::QOS`]: latest frame
//! only, safe overflow) with fewer ports, and the topic's own event service, so that a
//! [`crate::Waiter`] on the topic wakes on them.

use crate::error::{OpenError, PublishError};
use crate::names::{ServiceKind, Topic, service_name};
use crate::port::{QOS, open_event_service};
use crate::run_id::RunId;
use crate::service::PrivateIpc;
use iceoryx2::node::Node;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::ServiceName;
use iceoryx2::service::port_factory::publish_subscribe;
use std::mem::MaybeUninit;

/// Ports per byte service: one writer and one reader, and room for a restarted one each (each
/// reader's buffer is preallocated in the writer's segment: at 1 MiB a payload, few readers).
const BYTE_PORTS: usize = 2;

/// Opens (or creates) `topic`'s publish-subscribe service in run `run` for byte slices, with
/// [`QOS`] but for the port counts ([`BYTE_PORTS`]).
fn open_byte_service(
    node: &Node<PrivateIpc>,
    run: &RunId,
    topic: Topic,
) -> Result<publish_subscribe::PortFactory<PrivateIpc, [u8], ()>, OpenError> {
    let name = service_name(run, topic, ServiceKind::Data);
    let service =
        ServiceName::new(&name).map_err(|_| OpenError::InvalidServiceName(name.clone()))?;
    node.service_builder(&service)
        .publish_subscribe::<[u8]>()
        .max_publishers(BYTE_PORTS)
        .max_subscribers(BYTE_PORTS)
        .max_nodes(2 * BYTE_PORTS)
        .subscriber_max_buffer_size(QOS.subscriber_max_buffer_size)
        .subscriber_max_borrowed_samples(QOS.subscriber_max_borrowed_samples)
        .history_size(QOS.history_size)
        .enable_safe_overflow(QOS.safe_overflow)
        .open_or_create()
        .map_err(|source| OpenError::PublishSubscribe {
            service: name,
            source,
        })
}

/// Writes byte payloads of up to a fixed length on one topic, in place, and notifies its
/// readers after each.
#[derive(Debug)]
pub struct BytePublisher {
    port: iceoryx2::port::publisher::Publisher<PrivateIpc, [u8], ()>,
    notifier: Notifier<PrivateIpc>,
    max_len: usize,
}

impl BytePublisher {
    /// Opens `topic`'s services for payloads of up to `max_len` bytes and creates the ports.
    pub fn open(
        node: &Node<PrivateIpc>,
        run: &RunId,
        topic: Topic,
        max_len: usize,
    ) -> Result<Self, OpenError> {
        let port = open_byte_service(node, run, topic)?
            .publisher_builder()
            .initial_max_slice_len(max_len)
            .create()
            .map_err(|source| OpenError::Publisher {
                service: service_name(run, topic, ServiceKind::Data),
                source,
            })?;
        let notifier = open_event_service(node, run, topic)?
            .notifier_builder()
            .create()
            .map_err(|source| OpenError::Notifier {
                service: service_name(run, topic, ServiceKind::Event),
                source,
            })?;
        Ok(Self {
            port,
            notifier,
            max_len,
        })
    }

    /// The longest payload [`BytePublisher::publish_with`] takes.
    pub fn max_len(&self) -> usize {
        self.max_len
    }

    /// Loans `len` bytes of shared memory, lets `fill` write every one of them there, sends the
    /// chunk and wakes the topic's waiters. `fill` must initialise the whole slice (it is
    /// handed as `MaybeUninit` so that nothing is zeroed first); `len` above
    /// [`BytePublisher::max_len`] is a loan error.
    pub fn publish_with(
        &self,
        len: usize,
        fill: impl FnOnce(&mut [MaybeUninit<u8>]),
    ) -> Result<(), PublishError> {
        let mut sample = self
            .port
            .loan_slice_uninit(len)
            .map_err(PublishError::Loan)?;
        fill(sample.payload_mut());
        // SAFETY: `fill`'s contract is to initialise every byte of the slice it was given.
        let sample = unsafe { sample.assume_init() };
        sample.send().map_err(PublishError::Send)?;
        self.notifier.notify().map_err(PublishError::Notify)?;
        Ok(())
    }
}

/// Reads byte payloads on one topic in place.
#[derive(Debug)]
pub struct ByteSubscriber {
    port: iceoryx2::port::subscriber::Subscriber<PrivateIpc, [u8], ()>,
}

impl ByteSubscriber {
    /// Opens `topic`'s data service and creates the port (the latest payload only).
    pub fn open(node: &Node<PrivateIpc>, run: &RunId, topic: Topic) -> Result<Self, OpenError> {
        let port = open_byte_service(node, run, topic)?
            .subscriber_builder()
            .create()
            .map_err(|source| OpenError::Subscriber {
                service: service_name(run, topic, ServiceKind::Data),
                source,
            })?;
        Ok(Self { port })
    }

    /// Hands `read` the next received payload where it lies in shared memory and returns what
    /// `read` returned; `None` when nothing has arrived or the receive failed.
    pub fn receive_with<R>(&self, read: impl FnOnce(&[u8]) -> R) -> Option<R> {
        match self.port.receive() {
            Ok(Some(sample)) => Some(read(sample.payload())),
            Ok(None) | Err(_) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::IpcNode;

    #[test]
    fn a_payload_written_in_place_is_read_back_whole() {
        let run = RunId::fresh();
        {
            let node = IpcNode::create(&run, "bytes-test").unwrap();
            let topic = Topic::Sensors;
            let publisher = BytePublisher::open(node.node(), &run, topic, 70_000).unwrap();
            let subscriber = ByteSubscriber::open(node.node(), &run, topic).unwrap();
            assert_eq!(subscriber.receive_with(|b| b.len()), None);
            publisher
                .publish_with(65_536, |bytes| {
                    for (i, b) in bytes.iter_mut().enumerate() {
                        b.write(i as u8);
                    }
                })
                .unwrap();
            let (len, sum) = subscriber
                .receive_with(|b| (b.len(), b.iter().map(|&x| u64::from(x)).sum::<u64>()))
                .unwrap();
            assert_eq!(len, 65_536);
            // 256 runs of 0..=255.
            assert_eq!(sum, 256 * (255 * 256 / 2));
            assert!(publisher.publish_with(70_001, |_| {}).is_err());
        }
        crate::remove_run_resources(&run).unwrap();
        assert!(crate::run_files(&run).is_empty());
    }
}
