//! Deferred destruction: objects a frame in flight may still use are retired, not dropped.
//!
//! Each frame slot owns a [`RetireQueue`]. The owner of a slot drains it right after waiting
//! for the slot's fence, when no command buffer of that slot can still reference what was
//! retired into it. An object shared by every slot (size-dependent targets, descriptor sets
//! of attachments) is retired into all of them through one `Rc`, so it dies when the last
//! slot that might have used it has passed its fence. Nothing on the frame path waits for
//! the whole device.

use std::any::Any;
use std::rc::Rc;

#[derive(Default)]
pub struct RetireQueue {
    items: Vec<Rc<dyn Any>>,
}

impl RetireQueue {
    /// Keeps `object` alive until the next [`RetireQueue::drain`].
    pub fn retire<T: 'static>(&mut self, object: T) {
        self.items.push(Rc::new(object));
    }

    /// Keeps a shared `object` alive until this queue (and every other holder) drains.
    pub fn retire_shared(&mut self, object: Rc<dyn Any>) {
        self.items.push(object);
    }

    /// Drops everything retired (the caller waited for this slot's last submission).
    pub fn drain(&mut self) {
        self.items.clear();
    }

    pub fn len(&self) -> usize {
        self.items.len()
    }

    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
}

/// Retires `object` into every queue of `queues`: it lives until all of them have drained.
pub fn retire_into_all<'a, T: 'static>(queues: impl IntoIterator<Item = &'a mut RetireQueue>, object: T) {
    let shared: Rc<dyn Any> = Rc::new(object);
    for q in queues {
        q.retire_shared(shared.clone());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    /// Counts its drops.
    struct Probe<'a>(&'a Cell<u32>);
    impl Drop for Probe<'_> {
        fn drop(&mut self) {
            self.0.set(self.0.get() + 1);
        }
    }

    #[test]
    fn shared_object_lives_until_every_queue_drained() {
        // 'static is required by Any: leak one counter for the test.
        let dropped: &'static Cell<u32> = Box::leak(Box::new(Cell::new(0)));
        let mut slots = vec![RetireQueue::default(), RetireQueue::default(), RetireQueue::default()];
        retire_into_all(slots.iter_mut(), Probe(dropped));
        assert_eq!(slots.iter().map(RetireQueue::len).collect::<Vec<_>>(), [1, 1, 1]);
        slots[1].drain();
        slots[0].drain();
        assert_eq!(dropped.get(), 0, "dropped while a slot may still use it");
        slots[2].drain();
        assert_eq!(dropped.get(), 1);
    }

    #[test]
    fn retired_object_lives_until_its_queue_drains() {
        let dropped: &'static Cell<u32> = Box::leak(Box::new(Cell::new(0)));
        let mut q = RetireQueue::default();
        q.retire(Probe(dropped));
        q.retire(Probe(dropped));
        assert_eq!(dropped.get(), 0);
        q.drain();
        assert_eq!(dropped.get(), 2);
        assert!(q.is_empty());
    }
}
