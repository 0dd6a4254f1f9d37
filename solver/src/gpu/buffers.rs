//! Device buffers by name, their upload and read-back, and the bytes they hold on the device.
//!
//! Every array of the simulation is one buffer bound whole. A binding may not exceed the adapter's
//! `max_storage_buffer_binding_size` (128 MiB on lavapipe, 2–4 GiB on desktop GPUs); a scene whose
//! largest array would is refused with the array's name and size, rather than being split, because
//! the gathers read those arrays at random indices.

use super::device::GpuDevice;
use crate::error::SolverError;
use std::collections::BTreeMap;

#[derive(Default)]
pub struct Buffers {
    /// Each buffer with the length of its contents: bindings cover exactly that, so a kernel's
    /// arrayLength() is the element count even where the buffer is padded to the minimum size.
    map: BTreeMap<&'static str, (wgpu::Buffer, u64)>,
}

/// Usage of every simulation buffer: storage, copies both ways, and indirect dispatch arguments.
const USAGE: wgpu::BufferUsages = wgpu::BufferUsages::STORAGE
    .union(wgpu::BufferUsages::COPY_DST)
    .union(wgpu::BufferUsages::COPY_SRC)
    .union(wgpu::BufferUsages::INDIRECT);

impl Buffers {
    /// Creates `name` with `bytes` of contents. An empty array still gets one element of
    /// `elem` bytes (and at least 16): bindings may be neither empty nor smaller than the type.
    fn create(
        &mut self,
        gpu: &GpuDevice,
        name: &'static str,
        bytes: &[u8],
        elem: usize,
    ) -> Result<(), SolverError> {
        let size = (bytes.len().max(elem) as u64).max(16).next_multiple_of(4);
        let limit = gpu.limits.max_storage_buffer_binding_size;
        if size > limit {
            return Err(SolverError::Gpu(format!(
                "array `{name}` needs {:.1} MiB, more than this adapter binds at once ({:.1} MiB): \
                 the scene is too large for {}",
                size as f64 / 1048576.0,
                limit as f64 / 1048576.0,
                gpu.adapter.name
            )));
        }
        let buffer = gpu.checked(&format!("allocating `{name}`"), || {
            gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(name),
                size,
                usage: USAGE,
                mapped_at_creation: false,
            })
        })?;
        if !bytes.is_empty() {
            let padded = bytes.len().next_multiple_of(4);
            if padded == bytes.len() {
                gpu.queue.write_buffer(&buffer, 0, bytes);
            } else {
                let mut v = bytes.to_vec();
                v.resize(padded, 0);
                gpu.queue.write_buffer(&buffer, 0, &v);
            }
        }
        self.map.insert(name, (buffer, bytes.len() as u64));
        Ok(())
    }

    /// Creates `name` holding the Pod slice `data`.
    pub fn create_from<T: bytemuck::Pod>(
        &mut self,
        gpu: &GpuDevice,
        name: &'static str,
        data: &[T],
    ) -> Result<(), SolverError> {
        self.create(gpu, name, bytemuck::cast_slice(data), std::mem::size_of::<T>())
    }

    /// Creates `name` with `count` zeroed elements of `T`.
    pub fn create_zeroed<T: bytemuck::Pod>(
        &mut self,
        gpu: &GpuDevice,
        name: &'static str,
        count: usize,
    ) -> Result<(), SolverError> {
        self.create(
            gpu,
            name,
            &vec![0u8; count * std::mem::size_of::<T>()],
            std::mem::size_of::<T>(),
        )
    }

    /// The binding of `name`: its contents, or the whole (minimum-size) buffer of an empty array,
    /// which no kernel then reads.
    pub fn binding(&self, name: &str) -> Option<wgpu::BindingResource<'_>> {
        self.map.get(name).map(|(b, len)| {
            wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                buffer: b,
                offset: 0,
                size: std::num::NonZeroU64::new(*len),
            })
        })
    }

    /// A sub-range of `name` in bytes.
    pub fn range(&self, name: &str, offset: u64, size: u64) -> wgpu::BindingResource<'_> {
        wgpu::BindingResource::Buffer(wgpu::BufferBinding {
            buffer: self.buffer(name),
            offset,
            size: std::num::NonZeroU64::new(size),
        })
    }

    /// The buffer `name`, which the caller created.
    pub fn buffer(&self, name: &str) -> &wgpu::Buffer {
        &self
            .map
            .get(name)
            .unwrap_or_else(|| panic!("no buffer `{name}`"))
            .0
    }

    /// Overwrites the start of `name` with `data`.
    pub fn write<T: bytemuck::Pod>(&self, gpu: &GpuDevice, name: &str, data: &[T]) {
        if !data.is_empty() {
            gpu.queue
                .write_buffer(self.buffer(name), 0, bytemuck::cast_slice(data));
        }
    }

    /// Sum of the sizes of all buffers: the device memory this state holds.
    pub fn bytes(&self) -> u64 {
        self.map.values().map(|(b, _)| b.size()).sum()
    }

    /// Reads the first `bytes` bytes of each named buffer back, in one copy and one map.
    pub fn read(&self, gpu: &GpuDevice, requests: &[(&str, usize)]) -> Result<Vec<Vec<u8>>, SolverError> {
        let mut offsets = Vec::with_capacity(requests.len());
        let mut total = 0u64;
        for (_, bytes) in requests {
            offsets.push(total);
            total += (*bytes as u64).next_multiple_of(8);
        }
        if total == 0 {
            return Ok(requests.iter().map(|_| Vec::new()).collect());
        }
        let staging = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("read-back"),
            size: total,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        for ((name, bytes), off) in requests.iter().zip(&offsets) {
            let len = (*bytes as u64).next_multiple_of(4);
            if len > 0 {
                encoder.copy_buffer_to_buffer(self.buffer(name), 0, &staging, *off, len);
            }
        }
        gpu.queue.submit([encoder.finish()]);
        let slice = staging.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        gpu.wait()?;
        rx.recv()
            .map_err(|_| SolverError::Gpu("read-back was dropped".into()))?
            .map_err(|e| SolverError::Gpu(format!("read-back failed: {e}")))?;
        let view = slice
            .get_mapped_range()
            .map_err(|e| SolverError::Gpu(format!("read-back cannot be mapped: {e}")))?;
        let out = requests
            .iter()
            .zip(&offsets)
            .map(|((_, bytes), off)| view[*off as usize..*off as usize + bytes].to_vec())
            .collect();
        drop(view);
        staging.unmap();
        Ok(out)
    }
}

/// Bytes read back as a vector of `T`.
pub fn cast<T: bytemuck::Pod>(bytes: &[u8]) -> Vec<T> {
    bytemuck::pod_collect_to_vec(bytes)
}
