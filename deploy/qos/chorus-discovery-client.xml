<?xml version="1.0" encoding="UTF-8"?>
<!-- chorus QoS for networks without multicast: every process is a client of a Fast DDS
     discovery server (start one with: fastdds discovery -i 0 -l SERVER_IP -p 11811).
     Edit the server address below (or copy this file) for your network. -->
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
                        <discoveryProtocol>CLIENT</discoveryProtocol>
                        <discoveryServersList>
                            <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                                <metatrafficUnicastLocatorList>
                                    <locator>
                                        <udpv4>
                                            <address>127.0.0.1</address>
                                            <port>11811</port>
                                        </udpv4>
                                    </locator>
                                </metatrafficUnicastLocatorList>
                            </RemoteServer>
                        </discoveryServersList>
                        <leaseDuration><sec>4</sec></leaseDuration>
                        <!-- 16 announcements a lease: see chorus-udp.xml. -->
                        <leaseAnnouncement><sec>0</sec><nanosec>250000000</nanosec></leaseAnnouncement>
                    </discovery_config>
                </builtin>
            </rtps>
        </participant>
    </profiles>
</dds>
