"""``param``: list, get and dump a running node's parameters, as ``ros2 param`` does on a stock
install (the PyPI wheels have no ``ros2`` command line).

    vsd-run vsd_ros param list /controller
    vsd-run vsd_ros param get /controller kp
    vsd-run vsd_ros param dump /controller > controller.yaml    # a params file: --params-file

``dump`` prints the params-file YAML of ``ros2 param dump`` (``/node: ros__parameters: ...``,
dotted names nested). Through the node's own ``list_parameters`` / ``get_parameters``
services; a name without a value (rclpy answers a whole batch with nothing then) is asked
alone and printed as null with a warning. Exit status 0, 1 when the node does not answer
within ``--timeout`` s or has no such parameter, 2 for bad arguments.
"""
import argparse
import sys
import time

from vsd_ros.run import absolute, parse_node_args, session, tool_node
from vsd_ros.topic_echo import to_plain


def _parser():
    p = argparse.ArgumentParser(prog='param', description=__doc__.split('\n\n')[0])
    p.add_argument('verb', choices=('list', 'get', 'dump'))
    p.add_argument('node', help='node name, e.g. /controller')
    p.add_argument('name', nargs='?', help='the parameter (get)')
    p.add_argument('--timeout', type=float, default=10.0, metavar='S',
                   help='wait this long for the node (default 10 s)')
    return p


class _Client:
    def __init__(self, node, executor, fqn, deadline, stop):
        self.node, self.executor, self.fqn = node, executor, fqn
        self.deadline, self.stop = deadline, stop

    def call(self, srv_type, service, request):
        """The response, or None (and a line on stderr) when the node does not answer in time."""
        client = self.node.create_client(srv_type, f'{self.fqn}/{service}')
        try:
            while not client.service_is_ready():
                if self.stop or time.monotonic() > self.deadline:
                    print(f'param: node {self.fqn} not found (no {service} service)', file=sys.stderr)
                    return None
                self.executor.spin_once(timeout_sec=0.05)
            future = client.call_async(request)
            while not future.done():
                if self.stop or time.monotonic() > self.deadline:
                    print(f'param: {self.fqn} did not answer {service}', file=sys.stderr)
                    return None
                self.executor.spin_once(timeout_sec=0.05)
            return future.result()
        finally:
            self.node.destroy_client(client)

    def names(self):
        from rcl_interfaces.srv import ListParameters
        result = self.call(ListParameters, 'list_parameters', ListParameters.Request())
        return None if result is None else sorted(result.result.names)

    def values(self, names):
        """``{name: python value or None (no value)}``, or None when the node does not answer."""
        from rcl_interfaces.srv import GetParameters
        from rclpy.parameter import parameter_value_to_python
        result = self.call(GetParameters, 'get_parameters', GetParameters.Request(names=names))
        if result is None:
            return None
        if len(result.values) == len(names):
            return {n: parameter_value_to_python(v) for n, v in zip(names, result.values)}
        out = {}
        for name in names:          # the batch came back empty: ask each name alone
            one = self.call(GetParameters, 'get_parameters', GetParameters.Request(names=[name]))
            if one is None:
                return None
            out[name] = parameter_value_to_python(one.values[0]) if len(one.values) == 1 else None
            if out[name] is None:
                print(f'param: {self.fqn} gave no value for {name}', file=sys.stderr)
        return out


def nested(values):
    """``{'a.b': 1}`` -> ``{'a': {'b': 1}}``, as ``ros2 param dump`` writes dotted names."""
    out = {}
    for name in sorted(values):
        *path, last = name.split('.')
        level = out
        for key in path:
            level = level.setdefault(key, {})
        level[last] = to_plain(values[name])
    return out


def main(args=None):
    argv = list(sys.argv if args is None else ['param', *args])
    parser = _parser()
    opts = parse_node_args(parser, argv)
    if opts.verb == 'get' and not opts.name:
        parser.error('get needs the parameter name: param get NODE NAME')
    fqn = absolute(opts.node)
    import yaml
    with session(argv) as stop:
        node, executor = tool_node('param_client')
        try:
            client = _Client(node, executor, fqn, time.monotonic() + opts.timeout, stop)
            if opts.verb == 'get':
                if opts.name not in (client.names() or [opts.name]):
                    print(f'param: {fqn} has no parameter {opts.name}', file=sys.stderr)
                    return 1
                values = client.values([opts.name])
                if values is None:
                    return 1
                print(yaml.safe_dump(to_plain(values[opts.name]), default_flow_style=True).strip()
                      .removesuffix('...').strip())
                return 0
            names = client.names()
            if names is None:
                return 1
            if opts.verb == 'list':
                print('\n'.join(f'  {n}' for n in names))
                return 0
            values = client.values(names)
            if values is None:
                return 1
            print(yaml.safe_dump({fqn: {'ros__parameters': nested(values)}}, sort_keys=False,
                                 default_flow_style=None).rstrip('\n'))
            return 0
        finally:
            node.destroy_node()


if __name__ == '__main__':
    sys.exit(main())
