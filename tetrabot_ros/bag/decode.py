"""
Messages of a bag decoded into Python objects, without rclpy.

CDR decoding by mcap-ros2-support's public :class:`mcap_ros2.decoder.DecoderFactory`
from the ``ros2msg`` definition the bag stores for each topic (as
``ros2 bag record -s mcap`` and our BagWriter write it). The objects have the
message's fields as attributes (``msg.header.stamp.sec``, ``msg.data``, ...), as
rclpy's classes do. Needs the ``bag`` extra.
"""

from . import require_extra
from .reader import open_bag


def decoders(topics):
    """Return {topic: decode(bytes) -> message} for the CDR topics with a definition."""
    require_extra('mcap_ros2')
    from mcap.records import Schema
    from mcap_ros2.decoder import DecoderFactory

    factory = DecoderFactory()
    out = {}
    for n, (name, info) in enumerate(sorted(topics.items()), start=1):
        if not info.definition or info.definition_encoding != 'ros2msg':
            continue
        schema = Schema(id=n, name=info.msg_type, encoding='ros2msg',
                        data=info.definition.encode())
        decode = factory.decoder_for(info.serialization_format, schema)
        if decode is not None:
            out[name] = decode
    return out


def read_messages(path, topics=None, publish_time=False, strict=True):
    """
    Return {topic: [(log time ns, message), ...]} of a bag, in log-time order.

    ``topics``: the topics to decode (default: every one the bag can decode; a topic
    asked for that it cannot, without a ``ros2msg`` definition or not CDR, is a
    ValueError). With ``publish_time`` the items are (log time, publish time,
    message). With ``strict`` (the default) a damaged bag is a ValueError naming
    where it broke; otherwise what could be read is returned.
    """
    reader = open_bag(path)
    decode = decoders(reader.topics)
    if topics is None:
        topics = list(decode)
    undecodable = [t for t in topics if t in reader.topics and t not in decode]
    if undecodable:
        raise ValueError(f'{path}: cannot decode {", ".join(undecodable)} without rclpy '
                         '(no ros2msg definition stored, or not CDR)')
    out = {}
    for topic, _, data, log_ns, publish_ns in reader.messages(topics=topics):
        item = (log_ns, publish_ns) if publish_time else (log_ns,)
        out.setdefault(topic, []).append(item + (decode[topic](data),))
    if strict and reader.problems:
        raise ValueError(f'{path}: ' + '; '.join(str(p) for p in reader.problems))
    return out
