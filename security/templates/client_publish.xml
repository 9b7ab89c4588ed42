        <publish>
          <topics>
            <topic>wpca/query_requests</topic>
          </topics>
        </publish>
