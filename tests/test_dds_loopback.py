"""Every socket of every process we start is bound to loopback (127.0.0.0/8 or ::1).

A recorded flight runs on the node graph (7 nodes and the recorder, each its own process);
while it flies, the sockets of the launcher's descendants are read from /proc: each
process's socket inodes (``/proc/<pid>/fd`` -> ``socket:[inode]``) are looked up in
``/proc/<pid>/net/{udp,udp6,tcp,tcp6}`` and the local address of each must be loopback.
The test's own process (an rclpy node created here, as the in-process tests do) is checked
the same way. Every graph process must also map a Fast DDS shared-memory segment (the
profile keeps the SHM transport, the fast path of the lockstep graph). The sampling stops
when the flight ends; the test fails if it never saw the sockets of at least the seven graph
nodes, so that it cannot pass by seeing nothing.
"""
import ipaddress
import os
import subprocess
import sys
import time

import pytest

pytestmark = [pytest.mark.integration]

PROC_NET_FILES = ('udp', 'udp6', 'tcp', 'tcp6')
GRAPH_PROCESSES = 7


def _decode_address(hex_address):
    """``0100007F:1F90`` (as /proc/net/* writes it, host byte order) -> (ip, port)."""
    host, port = hex_address.split(':')
    raw = bytes.fromhex(host)
    # Each 32-bit word is in host (little-endian) order.
    raw = b''.join(raw[i:i + 4][::-1] for i in range(0, len(raw), 4))
    return ipaddress.ip_address(raw), int(port, 16)


def is_loopback(ip):
    """127.0.0.0/8, ::1, or an IPv4-mapped loopback address."""
    mapped = getattr(ip, 'ipv4_mapped', None)
    return (mapped or ip).is_loopback


def socket_inodes(pid):
    """Inodes of the sockets process ``pid`` holds open (empty if it has exited)."""
    inodes = set()
    try:
        names = os.listdir(f'/proc/{pid}/fd')
    except OSError:
        return inodes
    for name in names:
        try:
            target = os.readlink(f'/proc/{pid}/fd/{name}')
        except OSError:
            continue
        if target.startswith('socket:['):
            inodes.add(int(target[len('socket:['):-1]))
    return inodes


def bound_addresses(pid):
    """``[(protocol, ip, port)]`` of the IP sockets process ``pid`` holds."""
    inodes = socket_inodes(pid)
    found = []
    for protocol in PROC_NET_FILES:
        try:
            with open(f'/proc/{pid}/net/{protocol}', encoding='ascii') as stream:
                lines = stream.readlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            if int(fields[9]) in inodes:
                ip, port = _decode_address(fields[1])
                found.append((protocol, ip, port))
    return found


def maps_shared_memory_segment(pid):
    """Whether process ``pid`` maps a Fast DDS shared-memory segment (the SHM transport)."""
    try:
        with open(f'/proc/{pid}/maps', encoding='ascii', errors='replace') as stream:
            return any('/dev/shm/fastrtps_' in line for line in stream)
    except OSError:
        return False


def descendants(pid):
    """PIDs of every live descendant of ``pid``."""
    children = {}
    for entry in os.listdir('/proc'):
        if not entry.isdigit():
            continue
        try:
            with open(f'/proc/{entry}/stat', encoding='ascii') as stream:
                stat = stream.read()
        except OSError:
            continue
        ppid = int(stat.rsplit(')', 1)[1].split()[1])
        children.setdefault(ppid, []).append(int(entry))
    found, stack = [], [pid]
    while stack:
        for child in children.get(stack.pop(), ()):
            found.append(child)
            stack.append(child)
    return found


def test_decode_address_of_proc_net():
    assert _decode_address('0100007F:1F90') == (ipaddress.ip_address('127.0.0.1'), 8080)
    assert _decode_address('00000000:0050') == (ipaddress.ip_address('0.0.0.0'), 80)
    assert not is_loopback(ipaddress.ip_address('0.0.0.0'))
    assert is_loopback(_decode_address('00000000000000000000000001000000:0035')[0])
    assert is_loopback(ipaddress.ip_address('::ffff:127.0.0.1'))
    assert not is_loopback(ipaddress.ip_address('192.0.2.2'))


def test_every_socket_of_a_recorded_flight_is_on_loopback(tmp_path):
    launcher = subprocess.Popen(
        [sys.executable, '-m', 'rlv_bringup.launcher', '--duration', '60', '--quiet',
         '--record', str(tmp_path / 'bag'), '--run-dir', str(tmp_path / 'run')],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    seen, outside, with_shm = {}, set(), set()
    try:
        while launcher.poll() is None:
            for pid in descendants(launcher.pid):
                addresses = bound_addresses(pid)
                if addresses:
                    seen.setdefault(pid, set()).update(addresses)
                if maps_shared_memory_segment(pid):
                    with_shm.add(pid)
            time.sleep(0.2)
    finally:
        if launcher.poll() is None:
            launcher.kill()
        output = launcher.communicate(timeout=60)[0]
    assert launcher.returncode == 0, output
    for pid, addresses in seen.items():
        outside |= {(pid, proto, str(ip), port) for proto, ip, port in addresses
                    if not is_loopback(ip)}
    assert len(seen) >= GRAPH_PROCESSES, f'sockets seen in {len(seen)} processes only'
    assert not outside, f'sockets outside loopback: {sorted(outside)}'
    # The profile keeps the shared-memory transport: every DDS process maps its segment.
    assert len(with_shm) >= GRAPH_PROCESSES, f'{len(with_shm)} processes map a segment'


def test_sockets_of_an_in_process_node_are_on_loopback(ros_domain_id):
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node('loopback_probe', context=context)
        addresses = bound_addresses(os.getpid())
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
    assert addresses, 'the node opened no IP socket: nothing was checked'
    assert all(is_loopback(ip) for _, ip, _ in addresses), addresses
