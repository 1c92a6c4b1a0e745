//! Command pools, one-shot submission, fences and query pools.

use super::device::Device;
use super::encoder::Encoder;
use super::error::{Context, Result};
use ash::vk;
use std::sync::Arc;

/// An owned fence.
pub struct Fence {
    device: Arc<Device>,
    pub raw: vk::Fence,
}

impl Fence {
    pub fn new(device: &Arc<Device>, signaled: bool, name: &str) -> Result<Fence> {
        let flags = if signaled { vk::FenceCreateFlags::SIGNALED } else { vk::FenceCreateFlags::empty() };
        // SAFETY: valid create info.
        let raw = unsafe { device.raw.create_fence(&vk::FenceCreateInfo::default().flags(flags), None) }
            .ctx("vkCreateFence")?;
        device.name(raw, name);
        Ok(Fence { device: device.clone(), raw })
    }

    pub fn wait(&self) -> Result<()> {
        // SAFETY: valid fence of this device.
        unsafe { self.device.raw.wait_for_fences(&[self.raw], true, u64::MAX) }.ctx("vkWaitForFences")
    }

    pub fn reset(&self) -> Result<()> {
        // SAFETY: the fence is not in use by a pending submission (caller waited).
        unsafe { self.device.raw.reset_fences(&[self.raw]) }.ctx("vkResetFences")
    }
}

impl Drop for Fence {
    fn drop(&mut self) {
        // SAFETY: owners wait on the fence before dropping it.
        unsafe { self.device.raw.destroy_fence(self.raw, None) };
    }
}

/// A command pool with one primary command buffer and a fence: record, submit, wait.
pub struct CommandContext {
    device: Arc<Device>,
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    pub fence: Fence,
    pending: bool,
}

impl CommandContext {
    pub fn new(device: &Arc<Device>, name: &str) -> Result<CommandContext> {
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(device.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid create info.
        let pool = unsafe { device.raw.create_command_pool(&info, None) }.ctx("vkCreateCommandPool")?;
        device.name(pool, &format!("{name} pool"));
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: valid pool.
        let cmd = match unsafe { device.raw.allocate_command_buffers(&alloc) } {
            Ok(c) => c[0],
            Err(r) => {
                // SAFETY: nothing allocated from the pool.
                unsafe { device.raw.destroy_command_pool(pool, None) };
                return Err(super::error::map_result("vkAllocateCommandBuffers", r));
            }
        };
        device.name(cmd, name);
        let fence = Fence::new(device, false, &format!("{name} fence"))?;
        Ok(CommandContext { device: device.clone(), pool, cmd, fence, pending: false })
    }

    /// The command pool, for a library that allocates its own command buffers from it (and
    /// frees them before returning).
    pub fn pool(&self) -> vk::CommandPool {
        self.pool
    }

    /// Begins recording (one-time submit) and hands out the encoder that records into the
    /// command buffer. It borrows the context, so the command buffer cannot be submitted
    /// (or begun again) while anything still records into it.
    pub fn begin(&self) -> Result<Encoder<'_>> {
        // SAFETY: the command buffer is not pending (submit_and_wait waits).
        unsafe {
            self.device
                .raw
                .reset_command_buffer(self.cmd, vk::CommandBufferResetFlags::empty())
                .ctx("vkResetCommandBuffer")?;
            self.device
                .raw
                .begin_command_buffer(
                    self.cmd,
                    &vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
                )
                .ctx("vkBeginCommandBuffer")?;
        }
        // SAFETY: the command buffer is recording from here until `submit` or
        // `submit_and_wait`, which need the context mutably and so outlast every encoder.
        Ok(unsafe { Encoder::new(&self.device, self.cmd) })
    }

    /// Ends recording, submits, and waits for the GPU to finish.
    pub fn submit_and_wait(&mut self) -> Result<()> {
        // SAFETY: the command buffer is recording.
        unsafe { self.device.raw.end_command_buffer(self.cmd) }.ctx("vkEndCommandBuffer")?;
        let cmds = [self.cmd];
        let submit = vk::SubmitInfo::default().command_buffers(&cmds);
        self.device.submit(&[submit], self.fence.raw)?;
        self.pending = true;
        self.fence.wait()?;
        self.pending = false;
        self.fence.reset()
    }

    /// Ends recording and submits without waiting: waits on `wait` (semaphore, stage) and
    /// signals `signal`. Call [`CommandContext::wait`] before recording again.
    pub fn submit(&mut self, wait: &[(vk::Semaphore, vk::PipelineStageFlags)], signal: &[vk::Semaphore]) -> Result<()> {
        // SAFETY: the command buffer is recording.
        unsafe { self.device.raw.end_command_buffer(self.cmd) }.ctx("vkEndCommandBuffer")?;
        let cmds = [self.cmd];
        let (sems, stages): (Vec<_>, Vec<_>) = wait.iter().copied().unzip();
        let submit = vk::SubmitInfo::default()
            .command_buffers(&cmds)
            .wait_semaphores(&sems)
            .wait_dst_stage_mask(&stages)
            .signal_semaphores(signal);
        self.device.submit(&[submit], self.fence.raw)?;
        self.pending = true;
        Ok(())
    }

    /// Waits for the last [`CommandContext::submit`] to finish (no-op when none is pending).
    pub fn wait(&mut self) -> Result<()> {
        if self.pending {
            self.fence.wait()?;
            self.fence.reset()?;
            self.pending = false;
        }
        Ok(())
    }

    /// Records with `f`, submits and waits.
    pub fn run(mut self, f: impl FnOnce(&Encoder)) -> Result<()> {
        f(&self.begin()?);
        self.submit_and_wait()
    }
}

impl Drop for CommandContext {
    fn drop(&mut self) {
        if self.pending {
            let _ = self.fence.wait();
        }
        // SAFETY: the command buffer is not pending; freeing the pool frees it.
        unsafe { self.device.raw.destroy_command_pool(self.pool, None) };
    }
}

/// A query pool (timestamps, occlusion or pipeline statistics).
pub struct QueryPool {
    device: Arc<Device>,
    pub raw: vk::QueryPool,
    pub count: u32,
    pub kind: vk::QueryType,
    /// Values per query (pipeline statistics: one per enabled counter).
    pub values_per_query: u32,
}

impl QueryPool {
    pub fn new(
        device: &Arc<Device>,
        kind: vk::QueryType,
        count: u32,
        stats: vk::QueryPipelineStatisticFlags,
        name: &str,
    ) -> Result<QueryPool> {
        let info = vk::QueryPoolCreateInfo::default().query_type(kind).query_count(count).pipeline_statistics(stats);
        // SAFETY: valid create info; pipeline statistics enabled on the device when used.
        let raw = unsafe { device.raw.create_query_pool(&info, None) }.ctx(format!("vkCreateQueryPool {name}"))?;
        device.name(raw, name);
        let values_per_query = if kind == vk::QueryType::PIPELINE_STATISTICS { stats.as_raw().count_ones() } else { 1 };
        Ok(QueryPool { device: device.clone(), raw, count, kind, values_per_query })
    }

    /// Resets all queries (record before use in the same command buffer).
    pub fn cmd_reset(&self, cmd: vk::CommandBuffer) {
        // SAFETY: cmd is recording outside a render pass.
        unsafe { self.device.raw.cmd_reset_query_pool(cmd, self.raw, 0, self.count) };
    }

    /// Reads `n` queries' results (64-bit, waiting for availability).
    pub fn results(&self, n: u32) -> Result<Vec<u64>> {
        debug_assert_eq!(self.values_per_query, 1, "one counter per pipeline-statistics pool");
        let mut out = vec![0u64; n as usize];
        // SAFETY: out has room for n queries x values; the queries were written by a completed submission.
        unsafe {
            self.device.raw.get_query_pool_results(
                self.raw,
                0,
                &mut out,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        }
        .ctx("vkGetQueryPoolResults")?;
        Ok(out)
    }
}

impl Drop for QueryPool {
    fn drop(&mut self) {
        // SAFETY: no pending submission uses the pool (owners wait).
        unsafe { self.device.raw.destroy_query_pool(self.raw, None) };
    }
}
