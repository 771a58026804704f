"""Open a reach MCAP recording with the independent Python readers (`mcap`, `mcap-ros2-support`) and
print what they see as JSON: every channel with its schema, how many messages decode, the metadata.

Usage: python3 check_mcap.py FILE.mcap
"""
import json
import sys

from mcap.reader import make_reader
from mcap.decoder import DecoderFactory as BaseDecoderFactory
from mcap_ros2.decoder import DecoderFactory


class JsonDecoderFactory(BaseDecoderFactory):
    """Decodes `json` channels (the `mcap` package has no built-in JSON decoder)."""

    def decoder_for(self, message_encoding, schema):
        if message_encoding == "json":
            return lambda data: json.loads(data)
        return None


def main(path):
    out = {"channels": [], "metadata": []}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory(), JsonDecoderFactory()])
        summary = reader.get_summary()
        counts = {}
        firsts = {}
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            counts[channel.id] = counts.get(channel.id, 0) + 1
            if channel.id not in firsts:
                if channel.message_encoding == "cdr":
                    firsts[channel.id] = {"seq": decoded.seq, "q": list(decoded.q)} if hasattr(decoded, "q") else {}
                else:
                    firsts[channel.id] = decoded if isinstance(decoded, dict) else {}
        for cid, ch in sorted(summary.channels.items()):
            schema = summary.schemas.get(ch.schema_id)
            out["channels"].append({
                "topic": ch.topic,
                "message_encoding": ch.message_encoding,
                "schema_name": schema.name if schema else None,
                "schema_encoding": schema.encoding if schema else None,
                "schema_bytes": len(schema.data) if schema else 0,
                "decoded": counts.get(cid, 0),
                "first": firsts.get(cid),
            })
        f.seek(0)
        reader = make_reader(f)
        for m in reader.iter_metadata():
            out["metadata"].append({"name": m.name, "metadata": dict(m.metadata)})
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1])
