#!/usr/bin/env python3
"""Generates the C++ side of the BRIDS wire contract from idl/wire/brids.idl (build time).

The IDL is the one definition of every message. From it this script writes, into the build
tree (never committed):

  wire_types.hpp    brids::wire value types (one struct per IDL struct, members in IDL order,
                    owning std::string / std::vector / std::array), enums, constants, and for
                    each struct: its fully qualified IDL name, a member visitor
                    (ForEachMember) and whether it is a topic type; the IDL text and a
                    fingerprint of the members and constants (for the schema-version check); TopicValue
                    (a variant of every topic type) and the member-type traits generic code
                    uses (WireStruct, IsSequence, IsArray).
  wire_convert.hpp  ToC / FromC between those value types and the idlc-generated C structs
                    (included by idl/dds/wire_traits.cpp only).
  brids_c.idl       the IDL handed to idlc: the same text without @default annotations, which
                    idlc 0.10's C generator warns about and ignores (the C++ types use them).

It understands the subset of IDL 4 the contract uses: modules, const, enum, @appendable
[@nested] struct with members of the basic types, string, sequence<T>, fixed arrays, enums and
nested structs, @key and @default(value) on members, // comments. Anything else stops the
build with file:line and what was not understood.

Usage: gen_wire.py IDL OUT_DIR
"""
import hashlib
import os
import re
import sys

BASIC = {
    "boolean": ("bool", "false"),
    "octet": ("std::uint8_t", "0"),
    "uint16": ("std::uint16_t", "0"),
    "int16": ("std::int16_t", "0"),
    "uint32": ("std::uint32_t", "0"),
    "int32": ("std::int32_t", "0"),
    "uint64": ("std::uint64_t", "0"),
    "int64": ("std::int64_t", "0"),
    "float": ("float", "0"),
    "double": ("double", "0"),
}


class IdlError(Exception):
    pass


def camel(name):
    return "".join(p[:1].upper() + p[1:].lower() for p in name.split("_") if p)


def const_name(name):  # WIRE_SCHEMA_VERSION -> kWireSchemaVersion
    return "k" + camel(name)


def enumerator_names(values):
    """ENTITY_ROBOT, ENTITY_INSECT -> kRobot, kInsect (the common prefix up to a '_' dropped)."""
    prefix = os.path.commonprefix(values) if len(values) > 1 else ""
    prefix = prefix[: prefix.rfind("_") + 1] if "_" in prefix else ""
    return ["k" + camel(v[len(prefix):]) for v in values]


def parse(path):
    text = open(path, encoding="utf-8").read()
    lines = text.split("\n")
    consts, enums, structs, order = [], {}, {}, []
    pending_comment = []
    pending_annotations = ""
    i = 0
    module_depth = 0

    def fail(lineno, what):
        raise IdlError(f"{path}:{lineno}: {what}")

    while i < len(lines):
        raw = lines[i]
        lineno = i + 1
        line = raw.strip()
        i += 1
        if not line:
            pending_comment = []
            continue
        if line.startswith("//"):
            pending_comment.append(line[2:].strip())
            continue
        if re.fullmatch(r"(@\w+\s*)+", line):  # annotations on their own line, for what follows
            pending_annotations += line + " "
            continue
        if pending_annotations and re.match(r"struct\s", line):
            line = pending_annotations + line
        pending_annotations = ""
        m = re.match(r"module\s+(\w+)\s*\{$", line)
        if m:
            module_depth += 1
            pending_comment = []
            continue
        if re.match(r"\};\s*(//.*)?$", line) and module_depth > 0:
            module_depth -= 1
            continue
        m = re.match(r"const\s+(\w+)\s+(\w+)\s*=\s*([-\w]+)\s*;\s*(//.*)?$", line)
        if m:
            ctype, name, value = m.group(1), m.group(2), m.group(3)
            if ctype not in BASIC:
                fail(lineno, f"const {name}: type '{ctype}' is not a basic type")
            consts.append((name, ctype, value, pending_comment))
            pending_comment = []
            continue
        m = re.match(r"enum\s+(\w+)\s*\{(.*)$", line)
        if m:
            name, body = m.group(1), m.group(2)
            while "}" not in body:
                if i >= len(lines):
                    fail(lineno, f"enum {name} is not closed")
                body += "\n" + lines[i]
                i += 1
            inner = body[: body.index("}")]
            values = []
            for part in re.sub(r"//[^\n]*", "", inner).split(","):
                part = part.strip()
                if part:
                    if not re.fullmatch(r"\w+", part):
                        fail(lineno, f"enum {name}: enumerator '{part}' not understood")
                    values.append(part)
            enums[name] = {"values": values, "comment": pending_comment, "line": lineno}
            order.append(("enum", name))
            pending_comment = []
            continue
        m = re.match(r"((?:@\w+\s+)*)struct\s+(\w+)\s*\{$", line)
        if m:
            annotations = m.group(1).split()
            name = m.group(2)
            for a in annotations:
                if a not in ("@appendable", "@nested"):
                    fail(lineno, f"struct {name}: annotation {a} not supported (only @appendable, @nested)")
            if "@appendable" not in annotations:
                fail(lineno, f"struct {name}: every wire type must be @appendable (append-only evolution)")
            members = []
            member_comment = []
            while True:
                if i >= len(lines):
                    fail(lineno, f"struct {name} is not closed")
                mraw = lines[i]
                mline = mraw.strip()
                mlineno = i + 1
                i += 1
                if mline.startswith("};"):
                    break
                if not mline:
                    member_comment = []
                    continue
                if mline.startswith("//"):
                    member_comment.append(mline[2:].strip())
                    continue
                mm = re.match(
                    r"((?:@\w+(?:\([^)]*\))?\s+)*)(sequence<\s*\w+\s*>|\w+)\s+(\w+)\s*(\[\s*(\w+)\s*\])?\s*;\s*(//\s?(.*))?$",
                    mline)
                if not mm:
                    fail(mlineno, f"struct {name}: member not understood: '{mline}'")
                annos = re.findall(r"@(\w+)(?:\(([^)]*)\))?", mm.group(1) or "")
                key = False
                default = None
                for aname, aval in annos:
                    if aname == "key":
                        key = True
                    elif aname == "default":
                        default = aval.strip()
                    else:
                        fail(mlineno, f"{name}: annotation @{aname} not supported on members")
                mtype = mm.group(2).replace(" ", "")
                members.append({
                    "name": mm.group(3), "type": mtype, "array": mm.group(5), "key": key,
                    "default": default, "comment": mm.group(7) or "", "before": member_comment,
                    "line": mlineno})
                member_comment = []
            structs[name] = {"members": members, "nested": "@nested" in annotations,
                             "comment": pending_comment, "line": lineno}
            order.append(("struct", name))
            pending_comment = []
            continue
        fail(lineno, f"not understood: '{line}'")
    return text, consts, enums, structs, order


def check_types(path, consts, enums, structs, order):
    known_consts = {c[0]: c for c in consts}
    defined = set()
    for kind, name in order:
        if kind == "struct":
            for m in structs[name]["members"]:
                t = m["type"]
                elem = t[len("sequence<"):-1] if t.startswith("sequence<") else t
                if elem not in BASIC and elem != "string" and elem not in defined:
                    raise IdlError(f"{path}:{m['line']}: {name}.{m['name']}: type '{elem}' is not "
                                   "a basic type, string, or an enum/struct defined above")
                if m["array"] and not m["array"].isdigit() and m["array"] not in known_consts:
                    raise IdlError(f"{path}:{m['line']}: {name}.{m['name']}: array bound "
                                   f"'{m['array']}' is neither a number nor a const")
        defined.add(name)


def cpp_type(t, enums, structs):
    if t.startswith("sequence<"):
        return f"std::vector<{cpp_type(t[9:-1], enums, structs)}>"
    if t in BASIC:
        return BASIC[t][0]
    if t == "string":
        return "std::string"
    return t  # enum or struct of the same namespace


def cpp_default(m, enums):
    t = m["type"]
    if m["array"] or t.startswith("sequence<") or t == "string":
        return "{}"
    if t in enums:
        names = enumerator_names(enums[t]["values"])
        if m["default"] is not None:
            if m["default"] not in enums[t]["values"]:
                raise IdlError(f"@default({m['default']}) is not an enumerator of {t}")
            return f"{t}::{names[enums[t]['values'].index(m['default'])]}"
        return f"{t}::{names[0]}"
    if t in BASIC:
        if m["default"] is not None:
            return "true" if m["default"] == "TRUE" else "false" if m["default"] == "FALSE" else m["default"]
        return BASIC[t][1]
    return "{}"  # nested struct


def array_bound(m, consts):
    b = m["array"]
    return b if b.isdigit() else const_name(b)


def fingerprint(consts, enums, structs, order):
    """A hash of what decodes a sample and what its values mean: types, members, their types
    and order, keys, and the constants' values (but WIRE_SCHEMA_VERSION's own). Constants count
    from schema 8 on (INSECT_ENTITY_ID 100 -> 0): the fingerprints listed for 6 and 7 hashed
    the types alone."""
    parts = [f"const {name} = {value}" for name, _, value, _ in consts
             if name != "WIRE_SCHEMA_VERSION"]
    for kind, name in order:
        if kind == "enum":
            parts.append(f"enum {name} {{{','.join(enums[name]['values'])}}}")
        else:
            s = structs[name]
            ms = ";".join(f"{'@key ' if m['key'] else ''}{m['type']} {m['name']}"
                          f"{'[' + m['array'] + ']' if m['array'] else ''}" for m in s["members"])
            parts.append(f"struct {name}{' @nested' if s['nested'] else ''} {{{ms}}}")
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()[:16]


def cxx_string(text):
    return "R\"brids_idl(" + text + ")brids_idl\""


def write_types(out, text, consts, enums, structs, order, fp):
    w = []
    w.append("// Generated by idl/wire/gen_wire.py from idl/wire/brids.idl. Do not edit: edit the IDL.")
    w.append("#pragma once\n")
    w.append("#include <array>\n#include <cstdint>\n#include <string>\n#include <string_view>\n#include <type_traits>\n#include <variant>\n#include <vector>\n")
    w.append("namespace brids::wire {\n")
    for name, ctype, value, comment in consts:
        for c in comment:
            w.append(f"// {c}")
        w.append(f"inline constexpr {BASIC[ctype][0]} {const_name(name)} = {value};")
    w.append("")
    w.append("// A hash of every type's members, their types and order and keys (see "
             "idl/wire/schema_versions.txt).")
    w.append(f"inline constexpr std::string_view kWireSchemaFingerprint = \"{fp}\";")
    w.append("// The IDL text of the contract (the schema of every recorded channel).")
    w.append(f"inline constexpr std::string_view kWireIdl = {cxx_string(text)};")
    w.append("")
    for kind, name in order:
        if kind == "enum":
            e = enums[name]
            for c in e["comment"]:
                w.append(f"// {c}")
            names = enumerator_names(e["values"])
            body = ", ".join(f"{n} = {k}" for k, n in enumerate(names))
            w.append(f"enum class {name} : std::uint32_t {{ {body} }};")
            w.append(f"inline constexpr std::uint32_t k{name}Count = {len(names)};")
            w.append(f"inline bool IsKnown({name} v) {{ return static_cast<std::uint32_t>(v) < k{name}Count; }}")
            w.append("")
            continue
        s = structs[name]
        for c in s["comment"]:
            w.append(f"// {c}")
        w.append(f"struct {name} {{")
        for m in s["members"]:
            for c in m["before"]:
                w.append(f"  // {c}")
            t = cpp_type(m["type"], enums, structs)
            if m["array"]:
                t = f"std::array<{t}, {array_bound(m, consts)}>"
            d = cpp_default(m, enums)
            init = "{}" if d == "{}" else f" = {d}"
            comment = f"  // {m['comment']}" if m["comment"] else ""
            if m["key"]:
                comment = "  // key" + (f"; {m['comment']}" if m["comment"] else "")
            w.append(f"  {t} {m['name']}{init};{comment}")
        w.append(f"  friend bool operator==(const {name}&, const {name}&) = default;")
        w.append("};")
        w.append("")
    # Reflection.
    w.append("// For each struct T: Describe<T>::kName (the fully qualified IDL name), kTopicType (not")
    w.append("// @nested), kMembers; ForEachMember(value, f) calls f(name, member) in IDL order.")
    w.append("template <typename T>\nstruct Describe;")
    for kind, name in order:
        if kind != "struct":
            continue
        s = structs[name]
        names = ", ".join(f"\"{m['name']}\"" for m in s["members"])
        w.append(f"template <>\nstruct Describe<{name}> {{")
        w.append(f"  static constexpr std::string_view kName = \"brids::wire::{name}\";")
        w.append(f"  static constexpr bool kTopicType = {'false' if s['nested'] else 'true'};")
        w.append(f"  static constexpr std::array<std::string_view, {len(s['members'])}> kMembers = {{{names}}};")
        w.append("};")
        for const in ("const ", ""):
            w.append(f"template <typename F>\nvoid ForEachMember({const}{name}& v, F&& f) {{")
            for m in s["members"]:
                w.append(f"  f(std::string_view(\"{m['name']}\"), v.{m['name']});")
            w.append("}")
    w.append("")
    topics = [n for k, n in order if k == "struct" and not structs[n]["nested"]]
    w.append("// X(Type) for every topic type, in IDL order.")
    w.append("#define BRIDS_WIRE_TOPIC_TYPES(X) " + " ".join(f"X({n})" for n in topics))
    w.append("")
    w.append("// Any topic type's value (the alternatives in IDL order).")
    w.append("using TopicValue = std::variant<" + ", ".join(topics) + ">;")
    w.append("")
    w.append("// What generic code (recording, export, test equipment) asks of a member's C++ type:")
    w.append("// a struct of the contract (it has a Describe), a sequence, a fixed array.")
    w.append("template <typename T>\nconcept WireStruct = requires { Describe<T>::kName; };")
    w.append("template <typename T>\nstruct IsSequence : std::false_type {};")
    w.append("template <typename E>\nstruct IsSequence<std::vector<E>> : std::true_type {};")
    w.append("template <typename T>\nstruct IsArray : std::false_type {};")
    w.append("template <typename E, std::size_t N>\nstruct IsArray<std::array<E, N>> : std::true_type {};")
    w.append("\n}  // namespace brids::wire")
    open(os.path.join(out, "wire_types.hpp"), "w").write("\n".join(w) + "\n")


def write_convert(out, enums, structs, order):
    w = []
    w.append("// Generated by idl/wire/gen_wire.py from idl/wire/brids.idl. Do not edit: edit the IDL.")
    w.append("// ToC fills a C sample that BORROWS the value's strings and buffers (valid while the")
    w.append("// value lives and until the next ToC of the same type on this thread: sequences of")
    w.append("// strings and structs borrow per-thread arrays); FromC deep-copies a C sample.")
    w.append("#pragma once\n")
    w.append("#include <dds/dds.h>\n")
    w.append("#include \"idl/wire/brids.h\"\n#include \"idl/wire/wire_types.hpp\"\n")
    w.append("namespace brids::dds::generated {\n")
    w.append("""template <typename Seq, typename Elem>
void BorrowSeq(const std::vector<Elem>& in, Seq& out) {
  out._maximum = static_cast<uint32_t>(in.size());
  out._length = static_cast<uint32_t>(in.size());
  out._buffer = const_cast<Elem*>(in.data());  // dds_write only reads it
  out._release = false;
}
template <typename Seq, typename CElem>
void BorrowArray(std::vector<CElem>& storage, Seq& out) {
  out._maximum = static_cast<uint32_t>(storage.size());
  out._length = static_cast<uint32_t>(storage.size());
  out._buffer = storage.data();
  out._release = false;
}
inline char* BorrowString(const std::string& in) { return const_cast<char*>(in.c_str()); }
template <typename Elem, typename Seq>
std::vector<Elem> CopySeq(const Seq& in) {
  if (in._buffer == nullptr || in._length == 0) return {};
  return std::vector<Elem>(in._buffer, in._buffer + in._length);
}
inline std::string CopyString(const char* in) { return in == nullptr ? std::string() : std::string(in); }
""")
    for kind, name in order:
        if kind != "struct":
            continue
        w.append(f"inline void ToC(const wire::{name}& v, brids_wire_{name}& c);")
        w.append(f"inline wire::{name} FromC(const brids_wire_{name}& c);")
    w.append("")

    def is_struct(t):
        return t in structs

    for kind, name in order:
        if kind != "struct":
            continue
        s = structs[name]
        to, fr = [], []
        for m in s["members"]:
            n, t = m["name"], m["type"]
            if m["array"]:
                elem = t
                if elem in BASIC:
                    to.append(f"  static_assert(sizeof(c.{n}) / sizeof(c.{n}[0]) == std::tuple_size_v<decltype(v.{n})>);")
                    to.append(f"  for (std::size_t i = 0; i < v.{n}.size(); ++i) c.{n}[i] = v.{n}[i];")
                    fr.append(f"  for (std::size_t i = 0; i < v.{n}.size(); ++i) v.{n}[i] = c.{n}[i];")
                else:
                    raise IdlError(f"{name}.{n}: arrays of {elem} are not supported by the generator")
            elif t.startswith("sequence<"):
                elem = t[9:-1]
                if elem in BASIC:
                    to.append(f"  BorrowSeq(v.{n}, c.{n});")
                    fr.append(f"  v.{n} = CopySeq<{BASIC[elem][0]}>(c.{n});")
                elif elem == "string":
                    to.append(f"  {{\n    thread_local std::vector<char*> storage;\n    storage.clear();\n"
                              f"    for (const std::string& s : v.{n}) storage.push_back(BorrowString(s));\n"
                              f"    BorrowArray(storage, c.{n});\n  }}")
                    fr.append(f"  for (uint32_t i = 0; c.{n}._buffer != nullptr && i < c.{n}._length; ++i) "
                              f"v.{n}.push_back(CopyString(c.{n}._buffer[i]));")
                elif is_struct(elem):
                    to.append(f"  {{\n    thread_local std::vector<brids_wire_{elem}> storage;\n"
                              f"    storage.assign(v.{n}.size(), brids_wire_{elem}{{}});\n"
                              f"    for (std::size_t i = 0; i < v.{n}.size(); ++i) ToC(v.{n}[i], storage[i]);\n"
                              f"    BorrowArray(storage, c.{n});\n  }}")
                    fr.append(f"  for (uint32_t i = 0; c.{n}._buffer != nullptr && i < c.{n}._length; ++i) "
                              f"v.{n}.push_back(FromC(c.{n}._buffer[i]));")
                else:
                    raise IdlError(f"{name}.{n}: sequences of {elem} are not supported by the generator")
            elif t == "string":
                to.append(f"  c.{n} = BorrowString(v.{n});")
                fr.append(f"  v.{n} = CopyString(c.{n});")
            elif t in enums:
                to.append(f"  c.{n} = static_cast<brids_wire_{t}>(static_cast<std::uint32_t>(v.{n}));")
                fr.append(f"  v.{n} = static_cast<wire::{t}>(static_cast<std::uint32_t>(c.{n}));")
            elif is_struct(t):
                to.append(f"  ToC(v.{n}, c.{n});")
                fr.append(f"  v.{n} = FromC(c.{n});")
            else:
                to.append(f"  c.{n} = v.{n};")
                fr.append(f"  v.{n} = c.{n};")
        w.append(f"inline void ToC(const wire::{name}& v, brids_wire_{name}& c) {{")
        w.extend(to)
        w.append("}")
        w.append(f"inline wire::{name} FromC(const brids_wire_{name}& c) {{\n  wire::{name} v;")
        w.extend(fr)
        w.append("  return v;\n}\n")
    w.append("}  // namespace brids::dds::generated")
    open(os.path.join(out, "wire_convert.hpp"), "w").write("\n".join(w) + "\n")


def main():
    if len(sys.argv) != 3:
        print(__doc__.strip().split("\n")[-1], file=sys.stderr)
        return 2
    idl, out = sys.argv[1], sys.argv[2]
    try:
        text, consts, enums, structs, order = parse(idl)
        check_types(idl, consts, enums, structs, order)
        fp = fingerprint(consts, enums, structs, order)
        os.makedirs(out, exist_ok=True)
        write_types(out, text, consts, enums, structs, order, fp)
        write_convert(out, enums, structs, order)
        c_idl = re.sub(r"@default\([^)]*\)\s*", "", text)
        open(os.path.join(out, "brids_c.idl"), "w").write(c_idl)
    except IdlError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
