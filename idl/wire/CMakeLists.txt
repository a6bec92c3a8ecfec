# idl/wire/: the DDS wire contract (IDL), generated at build time.
