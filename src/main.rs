//! The `whitted` command line.
use anyhow::Result;

fn main() -> Result<()> {
    let device = whitted::embree::Device::new()?;
    let info = device.info();
    println!(
        "Embree {} (headers {}), ISA {}, native packets {:?}, tasking {}",
        info.version,
        whitted::embree::sys::HEADER_VERSION,
        info.isa,
        info.native_packets,
        info.tasking_system
    );
    Ok(())
}
