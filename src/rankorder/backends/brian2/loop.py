"""The C++ that makes a cpp_standalone binary serve many executions from one process.

Brian2's run-time arguments (``main name=file ...``) change values between executions of one build, but each
execution runs all of ``main``: it loads the static arrays, creates every synapse, prepares the spike queues
and, at its end, writes every array to disk. With ten million synapses that is most of a short learning run.
Here Brian2's own slots for user code in ``main`` (``device.insert_code``: ``before_network_run``,
``after_network_run``) wrap the network's run in a loop: the synapses are created once, then each command
read from stdin (the results directory, then one ``name=value`` run-time argument per line, then an empty
line) is one execution. An execution sets the clocks back to zero and empties the monitors, applies its
arguments with Brian2's ``set_from_command_line`` (the same code that reads them from the command line), runs,
and writes only what rankorder reads back (:func:`outputs`), then prints :data:`DONE`. Everything else (the
weights, the neurons' state) stays in memory for the next execution: a later chunk of the same run continues
from it, and a new run starts from rest as every trial does (docs/semantics.md). End of input ends the process.
"""

from __future__ import annotations

DONE = "rankorder: execution done"  # the line that ends an execution's output on stdout


def outputs(names: dict, history: bool) -> dict:
    """The files an execution writes in its results directory: spikes, each plastic group's weights (and
    weight history), each group's synapse order (first execution of a process only)."""
    plastic = [k for k in names if k[1]]
    return {"monitor": ("spikes_i.dat", "spikes_t.dat"),
            "syn": {k: {"w": f"{names[k]}_w.dat"} for k in plastic},
            "history": {k: f"{names[k]}_w_history.dat" for k in plastic} if history else {},
            "order": {k: (f"{names[k]}_pre.dat", f"{names[k]}_post.dat") for k in names}}


def loop_code(device, build, recorders: dict, files: dict) -> tuple[str, str]:
    """(code before the network's run, code after it) in ``main``, for the objects of ``build``."""
    arr = device.get_array_name

    def vec(var):  # the std::vector (or DynamicArray2D) behind a dynamic variable
        return device.get_array_name(var, access_data=False)

    clocks = sorted({obj.clock for obj in _all_objects(build.network.objects)}, key=lambda c: c.name)
    mon = build.monitor.variables
    start = [
        "auto rankorder_write = [](const std::string& name, const char* data, size_t bytes) {",
        "    std::ofstream f(brian::results_dir + name, std::ios::binary | std::ios::out);",
        "    if (bytes) f.write(data, bytes);",
        "    if (!f) std::cout << \"Error writing \" << name << std::endl;",
        "};",
        "long rankorder_executions = 0;",
        "std::string rankorder_line;",
        "while (true) {",
        "    args.clear();",
        "    bool rankorder_any = false;",
        "    while (std::getline(std::cin, rankorder_line)) {",
        "        rankorder_any = true;",
        "        if (rankorder_line.empty()) break;",
        "        args.push_back(rankorder_line);",
        "    }",
        "    if (!rankorder_any || args.empty()) break;  // end of input: no more executions",
        "    brian::results_dir = args[0];",
        "    args.erase(args.begin());",
        f"    {build.network.name}.t = 0.0;",
    ]
    start += [f"    {arr(c.variables['t'])}[0] = 0.0; {arr(c.variables['timestep'])}[0] = 0;" for c in clocks]
    start += [f"    {vec(mon['i'])}.clear(); {vec(mon['t'])}.clear(); {arr(mon['N'])}[0] = 0;",
              f"    std::fill({arr(mon['count'])}, {arr(mon['count'])} + {build.group.N}, 0);"]
    for m in recorders.values():
        start.append(f"    {vec(m.variables['t'])}.clear(); {vec(m.variables['w'])}.resize(0, {len(m.record)});")

    def write(name, v, ctype):
        return f"    rankorder_write(\"{name}\", (const char*){v}.data(), {v}.size() * sizeof({ctype}));"

    fi, ft = files["monitor"]
    end = [write(fi, vec(mon["i"]), "int32_t"), write(ft, vec(mon["t"]), "double")]
    for key, f in files["syn"].items():
        end.append(write(f["w"], vec(build.syn[key].variables["w"]), "double"))
    for key, f in files["history"].items():
        h = vec(recorders[key].variables["w"])
        end += ["    {",
                f"        std::ofstream f(brian::results_dir + \"{f}\", std::ios::binary | std::ios::out);",
                f"        for (int r = 0; r < {h}.n; r++) f.write((const char*)&{h}(r, 0), {h}.m * sizeof(double));",
                f"        if (!f) std::cout << \"Error writing {f}\" << std::endl;",
                "    }"]
    end.append("    if (rankorder_executions == 0) {  // the synapses' order, checked once per process")
    for key, (fpre, fpost) in files["order"].items():
        v = build.syn[key].variables
        end += ["    " + write(fpre, vec(v["_synaptic_pre"]), "int32_t"),
                "    " + write(fpost, vec(v["_synaptic_post"]), "int32_t")]
    end += ["    }", "    rankorder_executions++;", f"    std::cout << \"{DONE}\" << std::endl;", "}",
            "return 0;  // the arrays need not be written again at the end"]
    return "\n".join(start), "\n".join(end)


def _all_objects(objs) -> set:
    """The objects and, recursively, the objects they contain (a group's thresholder, resetter, operations):
    each may run on a clock of its own."""
    out = set()
    for obj in objs:
        out |= {obj} | _all_objects(obj.contained_objects)
    return out
