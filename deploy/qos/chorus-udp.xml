<?xml version="1.0" encoding="UTF-8"?>
<!-- chorus QoS for several hosts: UDPv4 only (multicast discovery), its endpoint profiles are
     in chorus-endpoints.xml. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <profiles>
        <transport_descriptors>
            <transport_descriptor>
                <transport_id>chorus_udp</transport_id>
                <type>UDPv4</type>
                <sendBufferSize>4194304</sendBufferSize>
                <receiveBufferSize>4194304</receiveBufferSize>
            </transport_descriptor>
        </transport_descriptors>

        <participant profile_name="chorus.participant">
            <rtps>
                <userTransports>
                    <transport_id>chorus_udp</transport_id>
                </userTransports>
                <useBuiltinTransports>false</useBuiltinTransports>
                <builtin>
                    <discovery_config>
                        <leaseDuration><sec>4</sec></leaseDuration>
                        <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
                    </discovery_config>
                </builtin>
            </rtps>
        </participant>
    </profiles>
</dds>
