//! The G-buffer input set (set 1) of the subpasses that read the G-buffer through input
//! attachments (`shaders/common/gbuffer.glsl`): the subpass's input attachments in order,
//! with the AO texture after the G-buffer targets and depth (what the shaders'
//! `gbuffer_read` reads), then any further inputs. So the LIGHTING subpass has the targets,
//! depth, AO (and with `--msaa-shading list` the multisampled targets and depth after them:
//! what the complex-pixel classification reads), and the COMPOSE subpass the multisampled
//! targets, depth, AO and the single-sampled accumulation.

use super::{BuildCtx, SizeCtx};
use crate::render::plan::{Plan, Slot};
use crate::vk::{self as gpu, DescriptorPool, DescriptorSetLayout};
use ash::vk;

/// One binding of the set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Binding {
    /// Plan attachment `index` as an input attachment, with `aspect`.
    Input(u32, vk::ImageAspectFlags),
    /// The blurred SSAO term (a 1x1 white texture with SSAO off).
    Ao,
}

/// The set's bindings for subpass `subpass` of `plan`: the AO texture after the first
/// targets + 1 inputs (the G-buffer targets and depth).
fn bindings(plan: &Plan, subpass: usize) -> Vec<Binding> {
    let inputs = &plan.subpasses[subpass].inputs;
    let first = (plan.settings.gbuffer_targets.len() + 1).min(inputs.len());
    let input = |&(a, _, aspect): &(u32, vk::ImageLayout, vk::ImageAspectFlags)| Binding::Input(a, aspect);
    inputs[..first]
        .iter()
        .map(input)
        .chain(std::iter::once(Binding::Ao))
        .chain(inputs[first..].iter().map(input))
        .collect()
}

fn descriptor_type(b: Binding) -> vk::DescriptorType {
    match b {
        Binding::Input(..) => vk::DescriptorType::INPUT_ATTACHMENT,
        Binding::Ao => vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
    }
}

/// The set of one subpass: its layout and, once sized, its descriptor set.
pub(super) struct InputSet {
    pub layout: DescriptorSetLayout,
    subpass: usize,
    set: Option<(DescriptorPool, vk::DescriptorSet)>,
}

impl InputSet {
    pub fn new(ctx: &BuildCtx, name: &str) -> gpu::Result<InputSet> {
        let list: Vec<_> = bindings(ctx.plan, ctx.subpass)
            .into_iter()
            .enumerate()
            .map(|(i, b)| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(i as u32)
                    .descriptor_type(descriptor_type(b))
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::FRAGMENT)
            })
            .collect();
        let layout = DescriptorSetLayout::new(ctx.device, &list, &format!("{name} input set layout"))?;
        Ok(InputSet { layout, subpass: ctx.subpass, set: None })
    }

    /// Points a new set at the current attachments (every binding written), retiring the old.
    pub fn resize(&mut self, ctx: &mut SizeCtx) -> gpu::Result<()> {
        let list = bindings(ctx.plan, self.subpass);
        let inputs = list.iter().filter(|b| matches!(b, Binding::Input(..))).count() as u32;
        let pool = DescriptorPool::new(
            ctx.device,
            1,
            &[
                vk::DescriptorPoolSize { ty: vk::DescriptorType::INPUT_ATTACHMENT, descriptor_count: inputs },
                vk::DescriptorPoolSize { ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, descriptor_count: 1 },
            ],
            "G-buffer input descriptor pool",
        )?;
        let set = pool.allocate(&[self.layout.raw])?[0];
        let images: Vec<_> = list
            .iter()
            .map(|&b| match b {
                Binding::Input(a, aspect) => {
                    let view = ctx.targets.sampled_view(a).expect("input attachments are owned");
                    let layout = if aspect == vk::ImageAspectFlags::DEPTH {
                        vk::ImageLayout::DEPTH_READ_ONLY_STENCIL_ATTACHMENT_OPTIMAL
                    } else {
                        vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL
                    };
                    (descriptor_type(b), view, layout, vk::Sampler::null())
                }
                Binding::Ao => {
                    let ao = match ctx.plan.find(Slot::Ao).and_then(|a| ctx.targets.image(a)) {
                        Some(ao) => ao.view.raw,
                        None => ctx.scene.materials.textures.white.view.raw,
                    };
                    (descriptor_type(b), ao, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL, ctx.samplers.nearest.raw)
                }
            })
            .collect();
        ctx.device.write_image_set(set, &images);
        if let Some(old) = self.set.replace((pool, set)) {
            ctx.retired.retire(old);
        }
        Ok(())
    }

    pub fn set(&self) -> vk::DescriptorSet {
        self.set.as_ref().expect("resized before the first frame").1
    }
}
