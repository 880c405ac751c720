// geometry_msgs/msg/PoseStamped for ROS 2 tools: its ros2msg definition (from @foxglove/rosmsg-msgs-common's Jazzy
// definitions, with the ROS 2 builtin_interfaces/Time spelled out) and CDR encoding (@foxglove/rosmsg2-serialization).
import { parse, stringify } from '@foxglove/rosmsg';
import { ros2jazzy } from '@foxglove/rosmsg-msgs-common';
import { MessageWriter } from '@foxglove/rosmsg2-serialization';
import type { PoseStampedMsg } from '@roundel/protocol';

type Definitions = Record<string, { name?: string; definitions: { type: string; isComplex?: boolean; name: string }[] }>;

function withDependencies(name: string, all: Definitions, out: string[] = []): string[] {
  if (out.includes(name)) return out;
  if (!all[name]) throw new Error(`no ROS 2 message definition for ${name}`);
  out.push(name);
  for (const f of all[name].definitions) if (f.isComplex) withDependencies(f.type, all, out);
  return out;
}

/** ros2msg text of a message and its dependencies, as MCAP's ros2msg profile and Foxglove want it. */
function ros2msgText(name: string): string {
  const all = ros2jazzy as unknown as Definitions;
  const text = stringify(withDependencies(name, all).map((n) => all[n]) as never);
  // rosmsg-msgs-common writes the header stamp as the ROS 1 primitive `time`; ROS 2 names it builtin_interfaces/Time.
  return (
    text.replace(/^time stamp$/m, 'builtin_interfaces/Time stamp') +
    '\n================================================================================\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n'
  );
}

export const POSE_STAMPED_ROS2 = 'geometry_msgs/msg/PoseStamped';
export const POSE_STAMPED_ROS2MSG = ros2msgText('geometry_msgs/PoseStamped');

const writer = new MessageWriter(parse(POSE_STAMPED_ROS2MSG, { ros2: true }));

/** CDR bytes of a PoseStamped (the protocol's toPoseStamped output; ROS 1 stamp spellings are dropped). */
export function encodePoseStamped(m: PoseStampedMsg): Uint8Array {
  return writer.writeMessage({
    header: { stamp: { sec: m.header.stamp.sec, nanosec: m.header.stamp.nanosec }, frame_id: m.header.frame_id },
    pose: m.pose,
  });
}
