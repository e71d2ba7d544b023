"""Base class of the reactive nodes (guidance, observers, controllers, monitor).

A reactive node subscribes to its input topics, checks each message (finite values, stamp on
the step grid), feeds a `rlv_common.lockstep.StepSynchronizer` keyed by the step index of
the stamp and runs ``on_step(step, values)`` once the inputs of a step are complete
(lockstep) or when its trigger inputs arrive (real time). It stamps what it publishes with
the step of the inputs it used (or k+1 for the pipelined value of the next step).

Faults: a non-finite value is rejected (never passed to the core); in lockstep the node then
ends with exit code 4 and a message naming the topic and step, in real time it logs and
holds the last good value. A node whose inputs stop for ``stall_timeout`` seconds of wall
time after it started ends with exit code 3 naming the topics it still waits for. A node
ends normally (exit 0) after its last step (``duration / dt``).

Codec (parameter ``codec``): ``struct`` (default) subscribes with ``raw=True`` and decodes
the CDR bytes with `rlv_common.cdr` (no message objects), and publishes bytes encoded the
same way; ``rclpy`` uses rclpy's message objects (the reference path, kept to measure the
difference and to cross-check: both give the same floats bit for bit).
"""
import math

from geometry_msgs.msg import Vector3Stamped

from rlv_common import cdr
from rlv_common import conversions as conv
from rlv_common.core.timebase import NS_PER_S
from rlv_common.lockstep import LOCKSTEP, LockstepFault, StepSynchronizer, Watchdog
from rlv_common.node_main import EXIT_NON_FINITE, EXIT_STALLED, GraphNode
from rlv_common.qos import DATA_QOS


class ReactiveNode(GraphNode):
    """Subscribe to ``inputs`` and call `on_step` per complete step; see the module doc.

    Subclasses call `setup_inputs` at the end of their constructor.
    """

    def __init__(self, node_name, **kwargs):
        super().__init__(node_name, **kwargs)
        self.declare_time_base()
        self.declare_stall_timeouts('wall time without a complete step before the node ends '
                                    'with an error naming the missing topics [s]')
        self.codec = self.declare_choice('codec', cdr.CODEC_STRUCT, cdr.CODECS,
                                         'message (de)serialisation of the node graph')
        self.rejected = 0
        self.started = False
        self._sync = None

    def setup_inputs(self, inputs, trigger=None):
        """Subscribe to ``inputs`` = [(topic, msg_type)] and build the synchroniser.

        Parameters
        ----------
        trigger : sequence of str, optional
            Real time: topics that must carry the same step to run a step (default all).
        """
        names = [topic for topic, _ in inputs]
        trigger_slots = None if trigger is None else [names.index(t) for t in trigger]
        self._sync = StepSynchronizer(names, self._run_step, mode=self.mode,
                                      trigger_slots=trigger_slots)
        raw = self.codec == cdr.CODEC_STRUCT
        for slot, (topic, msg_type) in enumerate(inputs):
            if msg_type is Vector3Stamped:
                decode = cdr.decode_vector if raw else conv.vector_from_msg
                callback = self._vector_callback(slot, topic, decode)
            else:
                decode = cdr.decode_odometry if raw else conv.odometry_from_msg
                callback = self._odometry_callback(slot, topic, decode)
            self.create_subscription(msg_type, topic, callback, DATA_QOS, raw=raw)
        self._watchdog = Watchdog(self.stall_timeout)
        self.create_wall_timer(0.25, self._check_progress)

    # -- input checks -----------------------------------------------------------------------
    def _vector_callback(self, slot, topic, decode):
        """``decode(msg) -> (stamp_ns, (x, y, z))``: CDR bytes or a message object."""
        put = self._put
        dt_ns = self.dt_ns
        isfinite = math.isfinite

        def on_vector(msg):
            try:
                stamp_ns, values = decode(msg)
            except cdr.CdrError as err:
                self._malformed(topic, err)
                return
            step, remainder = divmod(stamp_ns, dt_ns)
            if remainder or not (isfinite(values[0]) and isfinite(values[1])
                                 and isfinite(values[2])):
                self._reject(topic, stamp_ns, values)
                return
            put(slot, step, values)
        return on_vector

    def _odometry_callback(self, slot, topic, decode):
        def on_odometry(msg):
            try:
                decoded = decode(msg)
            except cdr.CdrError as err:
                self._malformed(topic, err)
                return
            step, remainder = divmod(decoded[0], self.dt_ns)
            if remainder or not conv.all_finite(conv.odometry_values(decoded)):
                self._reject(topic, decoded[0], conv.odometry_values(decoded))
                return
            self._put(slot, step, decoded)
        return on_odometry

    def _put(self, slot, step, values):
        if not self.started:
            self.started = True
            self._watchdog.kick()
            self.on_first_input(step)
        try:
            self._sync.put(slot, step, values)
        except LockstepFault as err:
            self.fail(str(err), EXIT_STALLED)

    def _malformed(self, topic, err):
        self.fail(f'{topic}: a message that is not a {topic} message: {err}', EXIT_NON_FINITE)

    def _reject(self, topic, stamp_ns, values):
        self.rejected += 1
        sec, nanosec = divmod(stamp_ns, NS_PER_S)
        message = (f'rejected {topic} stamped {sec}.{nanosec:09d} s: '
                   f'{tuple(values)} is not finite or not on the {self.dt:g} s step grid; '
                   f'it was not passed to the core')
        if self.mode == LOCKSTEP:
            self.fail(message, EXIT_NON_FINITE)
        elif self.rejected <= 10 or self.rejected % 1000 == 0:
            self.get_logger().error(message + f' (rejection {self.rejected})')

    # -- steps ------------------------------------------------------------------------------
    def _run_step(self, step, values):
        if self.done:
            return
        self._watchdog.kick()
        self.on_step(step, values)
        if step >= self.steps - 1:
            self.finish()

    def on_first_input(self, step):
        """Hook: the first valid input of the run arrived, stamped ``step``."""

    def on_step(self, step, values):
        """Run the core for ``step`` with ``values`` in input order (override)."""
        raise NotImplementedError

    def _check_progress(self):
        limit = self.stall_limit(first_step=self._sync is not None and
                                 self._sync.next_step == 0)
        if self.started and not self.done and self._watchdog.idle_time() > limit:
            missing = self._sync.missing()
            self.fail(f'no complete input set for {limit:g} s at step '
                      f'{self._sync.next_step} (t = {self._sync.next_step * self.dt:.2f} s): '
                      f'waiting for {", ".join(missing) or "nothing"}', EXIT_STALLED)

    # -- output helpers ---------------------------------------------------------------------
    def vector_publisher(self, topic, frame_id=conv.BODY_FRAME):
        """A publisher of ``topic``; returns ``publish(step, values)``.

        Codec ``struct``: the bytes of `rlv_common.cdr.VectorEncoder`; ``rclpy``: one
        pre-allocated message filled in place.
        """
        pub = self.create_publisher(Vector3Stamped, topic, DATA_QOS)
        dt_ns = self.dt_ns
        if self.codec == cdr.CODEC_STRUCT:
            encode = cdr.VectorEncoder(frame_id).encode

            def publish(step, values):
                pub.publish(encode(step * dt_ns, values))
            return publish
        msg = conv.make_vector_msg(frame_id)
        fill = conv.fill_vector

        def publish(step, values):
            pub.publish(fill(msg, step * dt_ns, values))
        return publish
