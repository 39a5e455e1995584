//! pfnav's iceoryx2 service variant: iceoryx2's `ipc::Service` with the run's management segment
//! kept in the private root directory instead of `/dev/shm` (why: see [`PrivateIpc`]).

use core::fmt::Debug;
use iceoryx2::prelude::ZeroCopySend;
use iceoryx2_bb_elementary_traits::testing::abandonable::Abandonable;
use iceoryx2_cal::shm_allocator::bump_allocator::BumpAllocator;
use iceoryx2_cal::shm_allocator::pool_allocator::PoolAllocator;
use iceoryx2_cal::{
    bag, dynamic_storage, event, hash, monitoring, reactor, resizable_shared_memory, serialize,
    shared_memory, static_storage, zero_copy_connection,
};

/// The iceoryx2 service variant of every pfnav node and port: inter-process, with the run's
/// management segment in the user's private root directory.
///
/// # Why a service variant of our own
///
/// Every iceoryx2 file of a run is private to its user (0600 or 0400) except
/// one: the *global management segment*, `<prefix><hash>_node.0_10_0.global_mgmt`, which holds
/// the counter iceoryx2 makes node ids from. iceoryx2 0.10 creates it in
/// `iceoryx2::node::global_management_segment` with `enable_global_access(true)`, hard-coded, and
/// the storage then `fchmod`s it to 0666 once it is initialised
/// (`iceoryx2-cal/src/dynamic_storage/posix_shared_memory.rs`). With `ipc::Service` it is a POSIX
/// shared-memory object, so it lands in `/dev/shm`, where any user can open it and write. That
/// is how a process of user `nobody` corrupted a root run's counter, after which every restart
/// failed with `UnableToGenerateUniqueNodeId`.
///
/// The ways to make it private, and why this one:
///
/// - **A config setting**: there is none. `Config` sets the segment's suffix
///   (`global.node.global_mgmt_suffix`) and prefix, never its permissions.
/// - **A umask** around node creation changes nothing: iceoryx2 sets every final mode with
///   `fchmod` (and re-applies a directory's mode after `mkdir`), which the umask does not filter.
///   Measured: under `umask 077` the segment is still 0666 and the node directory still 0750.
///   (And a umask is process-wide, racing every thread that creates files.)
/// - **A `chmod` after node creation** leaves a window: the segment is 0666 from iceoryx2's
///   `fchmod` until ours, during the rest of node creation. `/dev/shm` is world-readable, so
///   another user watching it with inotify can open the segment read-write in that window and
///   keep the descriptor; no later `chmod` takes it back.
/// - **This variant** changes the one piece of storage: the segment is iceoryx2's file-based
///   dynamic storage (`iceoryx2_cal::dynamic_storage::file`, the same code iceoryx2 uses for it
///   on Windows) placed in the run's root directory, which is the user's private root (0700,
///   see [`crate::private_root`]). Its mode bits are still 0666 for a moment, but no other user
///   can enter the directory that holds it, so there is no window; we then make it 0600 as
///   well ([`crate::IpcNode::create`]) so that every file's mode says what is true. Everything
///   else (payload, connections, events, monitoring) is `ipc::Service`'s own choice, type for
///   type.
///
/// The cost: implementing `iceoryx2::service::Service` needs its `#[doc(hidden)]`
/// `internal::ServiceInternal` trait (default methods only). iceoryx2 is pinned to one exact
/// version, so an upgrade that changes the trait fails to compile here rather than silently.
/// Every process of a run is the same binary, hence the same variant.
#[derive(Debug, Clone)]
pub struct PrivateIpc {}

impl iceoryx2::service::Service for PrivateIpc {
    type ServiceNameHasher = hash::recommended::Recommended;
    type StaticStorage = static_storage::recommended::Ipc;
    type ConfigSerializer = serialize::recommended::Recommended;
    // The one difference from `ipc::Service`: only the global management segment uses this
    // storage (iceoryx2 0.10), and a file under the private root is out of other users' reach.
    type PersistentDynamicStorage<T: Debug + Send + Sync + ZeroCopySend + 'static> =
        dynamic_storage::file::Storage<T>;
    type Bag = bag::recommended::Recommended;
    type DynamicStorage<T: Debug + Send + Sync + ZeroCopySend + 'static> =
        dynamic_storage::recommended::Ipc<T>;
    type SharedMemory = shared_memory::recommended::Ipc<PoolAllocator>;
    type ResizableSharedMemory = resizable_shared_memory::recommended::Ipc<PoolAllocator>;
    type Connection = zero_copy_connection::recommended::Ipc;
    type Event = event::recommended::Ipc;
    type Monitoring = monitoring::recommended::Ipc;
    type Reactor = reactor::recommended::Ipc;
    // `ipc::Service` takes `SingleThreaded`, an `Rc`: a fresh one per loaned sample, so every
    // publish allocated. The same single-threaded count in a pooled block allocates nothing once
    // a loop runs (see `crate::PooledRc`).
    type ArcThreadSafetyPolicy<T: Send + Debug + Abandonable> = crate::PooledRc<T>;
    type BlackboardMgmt<T: Send + Sync + Debug + ZeroCopySend + 'static> =
        dynamic_storage::recommended::Ipc<T>;
    type BlackboardPayload = shared_memory::recommended::Ipc<BumpAllocator>;
    type UniqueId = iceoryx2::unique_id_generator::unique_system_id::UniqueSystemId;
}

impl iceoryx2::service::internal::ServiceInternal<PrivateIpc> for PrivateIpc {}
