# DDS clients of the belief store's query topics (idl/README.md): one per DDS
# implementation, each using only the types generated from idl/wpca.idl.
# tests/clients/clients_test.sh runs both against a store.
add_subdirectory(fastdds_query)
add_subdirectory(cyclone_query)
