//! Device buffers by name, their upload and read-back, and the bytes they hold on the device.
//!
//! A binding may not exceed the adapter's `max_storage_buffer_binding_size` (128 MiB on lavapipe,
//! 2–4 GiB on desktop GPUs). Arrays that kernels read at any index (the per-particle ones) are
//! bound whole and must fit one binding; the others are bound in windows (see state.rs), so they
//! only have to fit one buffer (`max_buffer_size`). A scene that does not fit is refused with the
//! array's name and size.

use super::device::GpuDevice;
use crate::error::SolverError;
use std::collections::BTreeMap;

/// How kernels bind an array, which sets the limit it must keep.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Bound {
    /// In one binding.
    Whole,
    /// In windows no larger than a binding.
    Windows,
}

#[derive(Default)]
pub struct Buffers {
    /// Each buffer with the length of its contents: bindings cover exactly that, so a kernel's
    /// arrayLength() is the element count even where the buffer is padded to the minimum size.
    map: BTreeMap<String, (wgpu::Buffer, u64)>,
}

/// Usage of every simulation buffer: storage, copies both ways, and indirect dispatch arguments.
const USAGE: wgpu::BufferUsages = wgpu::BufferUsages::STORAGE
    .union(wgpu::BufferUsages::COPY_DST)
    .union(wgpu::BufferUsages::COPY_SRC)
    .union(wgpu::BufferUsages::INDIRECT);

/// Bytes staged at once by uploads and read-backs, so large arrays need no second host copy of
/// their own size.
const STAGING: u64 = 64 << 20;

impl Buffers {
    /// Creates `name` with room for `bytes` of contents, zeroed (wgpu zeroes new buffers). An
    /// empty array still gets one element of `elem` bytes (and at least 16): bindings may be
    /// neither empty nor smaller than the type.
    pub fn create_empty(
        &mut self,
        gpu: &GpuDevice,
        name: &str,
        bytes: u64,
        elem: usize,
        bound: Bound,
    ) -> Result<(), SolverError> {
        let size = bytes.max(elem as u64).max(16).next_multiple_of(4);
        let (limit, what) = match bound {
            Bound::Whole => (gpu.limits.max_storage_buffer_binding_size, "binds at once"),
            Bound::Windows => (gpu.limits.max_buffer_size, "allows in one buffer"),
        };
        if size > limit {
            return Err(SolverError::Gpu(format!(
                "array `{name}` needs {:.1} MiB, more than this adapter {what} ({:.1} MiB): \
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
        self.map.insert(name.to_string(), (buffer, bytes));
        Ok(())
    }

    /// Creates `name` holding the Pod slice `data`.
    pub fn create_from<T: bytemuck::Pod>(
        &mut self,
        gpu: &GpuDevice,
        name: &str,
        data: &[T],
        bound: Bound,
    ) -> Result<(), SolverError> {
        let bytes = std::mem::size_of_val(data) as u64;
        self.create_empty(gpu, name, bytes, std::mem::size_of::<T>(), bound)?;
        self.write_at(gpu, name, 0, data);
        Ok(())
    }

    /// Creates `name` with `count` zeroed elements of `T`.
    pub fn create_zeroed<T: bytemuck::Pod>(
        &mut self,
        gpu: &GpuDevice,
        name: &str,
        count: usize,
        bound: Bound,
    ) -> Result<(), SolverError> {
        let elem = std::mem::size_of::<T>();
        self.create_empty(gpu, name, (count * elem) as u64, elem, bound)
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
        self.write_at(gpu, name, 0, data);
    }

    /// Writes `data` into `name` from byte `offset` on, in pieces that are each submitted before
    /// the next is staged.
    pub fn write_at<T: bytemuck::Pod>(&self, gpu: &GpuDevice, name: &str, offset: u64, data: &[T]) {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        let buffer = self.buffer(name);
        for (k, piece) in bytes.chunks(STAGING as usize).enumerate() {
            let at = offset + k as u64 * STAGING;
            if piece.len() % 4 == 0 {
                gpu.queue.write_buffer(buffer, at, piece);
            } else {
                let mut v = piece.to_vec();
                v.resize(piece.len().next_multiple_of(4), 0);
                gpu.queue.write_buffer(buffer, at, &v);
            }
            if bytes.len() as u64 > STAGING {
                gpu.queue.submit([]);
            }
        }
    }

    /// Sum of the sizes of all buffers: the device memory this state holds.
    pub fn bytes(&self) -> u64 {
        self.map.values().map(|(b, _)| b.size()).sum()
    }

    /// Reads `count` elements of `T` of `name` from element `first` on.
    pub fn read<T: bytemuck::Pod>(
        &self,
        gpu: &GpuDevice,
        name: &str,
        first: usize,
        count: usize,
    ) -> Result<Vec<T>, SolverError> {
        let elem = std::mem::size_of::<T>();
        let mut out: Vec<T> = vec![T::zeroed(); count];
        let buffer = self.buffer(name);
        let base = (first * elem) as u64;
        // The staging buffer's bytes go straight into `out`: one copy on the host.
        let bytes: &mut [u8] = bytemuck::cast_slice_mut(&mut out);
        for (k, piece) in bytes.chunks_mut(STAGING as usize).enumerate() {
            read_bytes(gpu, buffer, base + k as u64 * STAGING, piece)?;
        }
        Ok(out)
    }
}

/// `into.len()` bytes of `buffer` from `offset` into `into`, through one staging buffer.
fn read_bytes(
    gpu: &GpuDevice,
    buffer: &wgpu::Buffer,
    offset: u64,
    into: &mut [u8],
) -> Result<(), SolverError> {
    let len = into.len() as u64;
    // Copies move multiples of four bytes from four-byte offsets.
    let start = offset - offset % 4;
    let end = (offset + len).next_multiple_of(4);
    let staging = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("read-back"),
        size: end - start,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    encoder.copy_buffer_to_buffer(buffer, start, &staging, 0, end - start);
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
    let skip = (offset - start) as usize;
    into.copy_from_slice(&view[skip..skip + into.len()]);
    drop(view);
    staging.unmap();
    Ok(())
}
