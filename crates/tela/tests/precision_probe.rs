use tela::{cpu_solver, Precision, Scene};

#[test]
#[ignore]
fn probe() {
    let mut s = Scene::load("paper-static").unwrap();
    if std::env::var("NOSPHERE").is_ok() { s.sphere = None; }
    if std::env::var("REFLECT").is_ok() { s.collision.response = tela::Response::Reflect; }
    let mut a = cpu_solver(&s, Precision::F32);
    let mut b = cpu_solver(&s, Precision::F64);
    for f in 1..=200 {
        a.step_frame().unwrap();
        b.step_frame().unwrap();
        if f % 20 == 0 {
            let pa = a.positions().unwrap();
            let pb = b.positions().unwrap();
            let d = pa.iter().zip(&pb).map(|(x, y)| ((x[0]-y[0]).powi(2)+(x[1]-y[1]).powi(2)+(x[2]-y[2]).powi(2)).sqrt()).fold(0.0, f64::max);
            println!("frame {f}: max |f32 - f64| = {d:.3e}");
        }
    }
}
