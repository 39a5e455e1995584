//! The answers event service over real iceoryx2 ports in one process: a module's potential
//! publisher notifies it with its slot's event id, and an [`ipc::AnswerListener`] wait reports
//! exactly the slots that answered, each once however many times it answered, and "every slot"
//! for a notification that names none (a writer of an older kit).

mod common;

use common::{in_fresh_run, potential};
use frames::{MAX_MODULES, ModuleId, ModuleMask, PotentialFrame};
use iceoryx2::service::port_factory::PortFactory;
use ipc::{IpcNode, Publisher, topics};
use std::time::Duration;

const PATIENCE: Duration = Duration::from_secs(5);
const SHORT: Duration = Duration::from_millis(20);

fn module_publisher(node: &IpcNode, slot: u8) -> Publisher<PotentialFrame> {
    node.publisher::<PotentialFrame>(topics::potential(ModuleId(slot)))
        .unwrap()
}

fn frame_of(slot: u8, tick: u64) -> PotentialFrame {
    let mut frame = potential(tick);
    frame.module = ModuleId(slot);
    frame
}

#[test]
fn an_answer_wait_woken_by_slots_3_and_17_reports_exactly_those() {
    in_fresh_run(|run| {
        let node = IpcNode::create(run, "answers-slots").unwrap();
        let answers = node.answer_listener().unwrap();
        let publishers: Vec<_> = [0, 3, 17, 31]
            .into_iter()
            .map(|slot| (slot, module_publisher(&node, slot)))
            .collect();
        for (slot, publisher) in &publishers {
            if [3, 17].contains(slot) {
                publisher.publish(&frame_of(*slot, 1)).unwrap();
            }
        }
        let woken = answers.wait(PATIENCE).unwrap();
        assert_eq!(woken.slots(), ModuleMask::of(&[ModuleId(3), ModuleId(17)]));
        assert!(!woken.any_slot());
        assert_eq!(woken.notifications(), 2);
        // Consumed: nothing is pending any more.
        assert!(answers.wait(SHORT).unwrap().is_empty());
        // The last slot has the last id.
        publishers[3].1.publish(&frame_of(31, 1)).unwrap();
        let woken = answers.wait(PATIENCE).unwrap();
        assert_eq!(
            woken.slots(),
            ModuleMask::of(&[ModuleId(MAX_MODULES as u8 - 1)])
        );
    });
}

#[test]
fn answers_of_one_slot_coalesce_and_its_topic_holds_the_newest_frame() {
    in_fresh_run(|run| {
        let node = IpcNode::create(run, "answers-merged").unwrap();
        let answers = node.answer_listener().unwrap();
        let publisher = module_publisher(&node, 5);
        let subscriber = node
            .subscriber::<PotentialFrame>(topics::potential(ModuleId(5)))
            .unwrap();
        for tick in 1..=3 {
            publisher.publish(&frame_of(5, tick)).unwrap();
        }
        let woken = answers.try_wait().unwrap();
        assert_eq!(woken.slots(), ModuleMask::of(&[ModuleId(5)]));
        assert_eq!(woken.notifications(), 3, "three answers, one slot");
        assert_eq!(subscriber.latest().map(|f| f.header.tick), Some(3));
        assert!(answers.try_wait().unwrap().is_empty());
    });
}

#[test]
fn a_notification_that_names_no_slot_asks_for_every_slot() {
    in_fresh_run(|run| {
        let node = IpcNode::create(run, "answers-any").unwrap();
        let answers = node.answer_listener().unwrap();
        // A writer that notifies with iceoryx2's default event id, as a module of an older kit
        // did.
        let name = iceoryx2::prelude::ServiceName::new(&ipc::answers_service_name(run)).unwrap();
        let service = node.node().service_builder(&name).event().open().unwrap();
        // A wait touches a counter per id: the service holds the slots' ids and no more.
        assert_eq!(
            service.static_config().event_id_max_value(),
            ipc::ANSWER_EVENT_ID_MAX
        );
        let plain = service.notifier_builder().create().unwrap();
        plain.notify().unwrap();
        module_publisher(&node, 2).publish(&frame_of(2, 1)).unwrap();
        let woken = answers.wait(PATIENCE).unwrap();
        assert!(woken.any_slot());
        assert_eq!(woken.slots(), ModuleMask::of(&[ModuleId(2)]));
        let present = ModuleMask::of(&[ModuleId(0), ModuleId(2), ModuleId(9)]);
        assert_eq!(woken.to_read(present), present);
        drop(plain);
    });
}
