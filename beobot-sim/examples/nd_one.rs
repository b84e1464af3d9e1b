//! One nearness-diagram run: `nd_one CONFIG SPEED`.
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let k: usize = std::env::args().nth(1).map_or(Ok(0), |s| s.parse())?;
    let v: f32 = std::env::args().nth(2).map_or(Ok(0.3), |s| s.parse())?;
    println!("{:?}", beobot_sim::nd_test::run(k, v)?);
    Ok(())
}
