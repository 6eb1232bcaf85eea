//! A Foxglove WebSocket client in a terminal: connects to `attn live --serve ADDR`, subscribes
//! to every channel, and when the server stops prints the messages and bytes it received per
//! topic. For checking a server without the Foxglove app, and for `scripts/bench_live.sh`.
//!
//! ```text
//! cargo run --release -p attn-cli --example foxglove_watch -- ws://127.0.0.1:8765
//! ```
#![allow(clippy::print_stdout)]

use std::collections::BTreeMap;

use tungstenite::Message;
use tungstenite::client::IntoClientRequest;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let url = std::env::args().nth(1).unwrap_or_else(|| "ws://127.0.0.1:8765".to_owned());
    let mut request = url.as_str().into_client_request()?;
    request.headers_mut().insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse()?);
    // the server may still be starting
    let mut client = loop {
        match tungstenite::connect(request.clone()) {
            Ok((client, _)) => break client,
            Err(_) => std::thread::sleep(std::time::Duration::from_millis(50)),
        }
    };
    let mut topics: BTreeMap<u32, String> = BTreeMap::new();
    let mut received: BTreeMap<String, (u64, u64)> = BTreeMap::new();
    loop {
        match client.read() {
            Ok(Message::Text(text)) => {
                let v: serde_json::Value = serde_json::from_str(&text)?;
                if v["op"] != "advertise" {
                    continue;
                }
                let mut subscriptions = Vec::new();
                for c in v["channels"].as_array().into_iter().flatten() {
                    let (Some(id), Some(topic)) = (c["id"].as_u64(), c["topic"].as_str()) else { continue };
                    topics.insert(id as u32, topic.to_owned());
                    subscriptions.push(serde_json::json!({"id": id, "channelId": id}));
                }
                let subscribe = serde_json::json!({"op": "subscribe", "subscriptions": subscriptions});
                client.send(Message::text(subscribe.to_string()))?;
            }
            Ok(Message::Binary(data)) if data.len() >= 13 && data[0] == 1 => {
                let subscription = u32::from_le_bytes(data[1..5].try_into()?);
                let topic = topics.get(&subscription).cloned().unwrap_or_else(|| format!("#{subscription}"));
                let entry = received.entry(topic).or_default();
                entry.0 += 1;
                entry.1 += data.len() as u64 - 13;
            }
            Ok(Message::Close(_)) | Err(_) => break,
            Ok(_) => {}
        }
    }
    for (topic, (messages, bytes)) in &received {
        println!("{topic}: {messages} messages, {bytes} bytes");
    }
    Ok(())
}
