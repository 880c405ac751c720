// The rosapi services stock rosbridge clients call (roslib's getTopics / getTopicType / getTopicsForType, roslibpy's
// get_topics, get_time …), answered from the topics the hub publishes. Service names with or without the leading slash.
import { rosTime } from '@roundel/protocol';

/** A topic the rosbridge endpoint publishes and its ROS message type (ROS 1 spelling, as rosapi reports it). */
export interface RosTopic {
  topic: string;
  type: string;
}

export type RosapiReply = { ok: true; values: Record<string, unknown> } | { ok: false; message: string };

/** Services answered, without the leading slash. */
export const ROSAPI_SERVICES = [
  'rosapi/topics',
  'rosapi/topic_type',
  'rosapi/topics_for_type',
  'rosapi/get_time',
  'rosapi/services',
  'rosapi/nodes',
] as const;

/** ROS 1 and ROS 2 spellings of a message type name compare equal (geometry_msgs/PoseStamped = geometry_msgs/msg/PoseStamped). */
const sameType = (a: string, b: string) => a.replace('/msg/', '/') === b.replace('/msg/', '/');

function stringArg(args: unknown, key: string): string | null {
  if (!args || typeof args !== 'object') return null;
  const v = Array.isArray(args) ? args[0] : (args as Record<string, unknown>)[key];
  return typeof v === 'string' ? v : null;
}

/** Answers one rosapi call, or null when `service` is not a rosapi service we know (the caller replies with a failure). */
export function callRosapi(service: string, args: unknown, topics: readonly RosTopic[], nowMs: number): RosapiReply | null {
  const name = service.replace(/^\//, '');
  switch (name) {
    case 'rosapi/topics':
      return { ok: true, values: { topics: topics.map((t) => t.topic), types: topics.map((t) => t.type) } };
    case 'rosapi/topic_type': {
      const topic = stringArg(args, 'topic');
      if (topic === null) return { ok: false, message: `${service}: expected args {"topic": "/roundel/<targetId>/pose"}` };
      // rosapi answers an unknown topic with an empty type, not a failure.
      return { ok: true, values: { type: topics.find((t) => t.topic === topic)?.type ?? '' } };
    }
    case 'rosapi/topics_for_type': {
      const type = stringArg(args, 'type');
      if (type === null) return { ok: false, message: `${service}: expected args {"type": "geometry_msgs/PoseStamped"}` };
      return { ok: true, values: { topics: topics.filter((t) => sameType(t.type, type)).map((t) => t.topic) } };
    }
    case 'rosapi/get_time':
      return { ok: true, values: { time: rosTime(nowMs) } };
    case 'rosapi/services':
      return { ok: true, values: { services: ROSAPI_SERVICES.map((s) => `/${s}`) } };
    case 'rosapi/nodes':
      return { ok: true, values: { nodes: ['/roundel_hub'] } };
    default:
      return null;
  }
}
