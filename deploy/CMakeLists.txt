# deploy/ holds data, not code: DDS profiles (compiled into navrl_common), presets,
# environment layouts and manifests. Installed beside the binary for users who edit them.
install(DIRECTORY dds presets envs models DESTINATION share/navrl
        # a training run's resumable state (deploy/models/README.md), not a model
        PATTERN "*.partial" EXCLUDE)
install(FILES install-deps.sh DESTINATION share/navrl PERMISSIONS OWNER_READ OWNER_WRITE
        OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
