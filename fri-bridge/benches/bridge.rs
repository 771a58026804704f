//! What the bridge adds to the command path, in process: one cycle of its own work — the KRC's packet
//! judged and decoded, the state built and encoded for zenoh, the client's command decoded, checked and
//! installed, the command packet built and encoded — beside a reference in the same run: one UDP
//! datagram of a command packet's size sent and received on loopback (the bridge adds two such legs,
//! KRC → bridge and bridge → KRC, to a robot that speaks zenoh itself).
//!
//! `cargo bench -p fri-bridge --bench bridge -- --output-format bencher`

use std::hint::black_box;
use std::net::{SocketAddr, UdpSocket};

use criterion::{criterion_group, criterion_main, Criterion};
use fri::{CmdData, InterfaceState, MsrData, Quality, CMD_SIZE, DOF, MSR_SIZE};
use fri_bridge::bridge::{Bridge, BridgeSettings};
use fri_bridge::link::{Link, Packet};
use protocol::codec::{decode_cdr_into, encode_cdr, CdrWriter};
use protocol::msg::robot::{ClockMode, ModeRequest, RobotCommand, RobotMode, RobotState};

fn settings() -> BridgeSettings {
    BridgeSettings::from_model("lwr", &robot_model::RobotModel::lwr4plus(), ClockMode::Realtime)
}

fn packet(counter: u16, buf: &mut [u8; MSR_SIZE]) -> &[u8] {
    let mut m = MsrData::default();
    m.head.send_seq = counter;
    m.intf.state = InterfaceState::Command.as_u16();
    m.intf.quality = Quality::Perfect.as_u16();
    m.intf.desired_msr_sample_time = 0.001;
    for j in 0..DOF {
        m.data.msr_jnt_pos[j] = 0.1 * j as f32 + f32::from(counter % 7) * 1e-4;
        m.data.msr_jnt_trq[j] = 10.0;
        m.data.gravity[j] = 9.0;
    }
    m.encode(buf)
}

fn bridge_benches(c: &mut Criterion) {
    let from = SocketAddr::from(([127, 0, 0, 1], 49938));
    let mut link = Link::new(None);
    let mut bridge = Bridge::new(settings()).unwrap();
    let mut msr = MsrData::default();
    let mut msr_buf = [0u8; MSR_SIZE];
    let first = packet(1, &mut msr_buf).to_vec();
    let Packet::New(seq) = link.accept(&first, from, &mut msr) else { panic!("the first packet") };
    bridge.on_msr(&msr, seq);
    bridge
        .on_mode(&ModeRequest { owner: Some("bench".into()), ..ModeRequest::mode(RobotMode::Impedance) })
        .unwrap();
    let q: Vec<f64> = (0..DOF).map(|j| 0.1 * j as f64).collect();
    let mut writer = CdrWriter::new();
    let command = RobotCommand::impedance(0, &q, &[50.0; DOF], &[0.7; DOF], &[1.0; DOF]);
    let mut command_bytes = encode_cdr(&command, &mut writer).to_vec();
    let mut state = RobotState::zeroed(DOF);
    let mut cmd_in = RobotCommand::default();
    let mut cmd_out = CmdData::default();
    let mut cmd_buf = [0u8; CMD_SIZE];
    let mut counter = 1u16;
    c.bench_function("fri_bridge_cycle", |b| {
        b.iter(|| {
            counter = counter.wrapping_add(1);
            let bytes = packet(counter, &mut msr_buf);
            let Packet::New(seq) = link.accept(bytes, from, &mut msr) else { panic!("a new packet") };
            bridge.on_msr(&msr, seq);
            bridge.state_into(&mut state);
            black_box(encode_cdr(&state, &mut writer).len());
            // The client's command answering this state (its seq patched in place: 8 bytes after the
            // 4-byte CDR header).
            command_bytes[4..12].copy_from_slice(&seq.to_le_bytes());
            decode_cdr_into(&command_bytes, &mut cmd_in).unwrap();
            bridge.on_command(&cmd_in).unwrap();
            bridge.fill_cmd(&mut cmd_out);
            black_box(cmd_out.encode(&mut cmd_buf).len())
        })
    });
    let a = UdpSocket::bind("127.0.0.1:0").unwrap();
    let b_sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let to = b_sock.local_addr().unwrap();
    let datagram = [7u8; CMD_SIZE];
    let mut recv = [0u8; 2048];
    c.bench_function("udp_loopback_datagram_reference", |b| {
        b.iter(|| {
            a.send_to(&datagram, to).unwrap();
            black_box(b_sock.recv_from(&mut recv).unwrap().0)
        })
    });
}

criterion_group!(benches, bridge_benches);
criterion_main!(benches);
