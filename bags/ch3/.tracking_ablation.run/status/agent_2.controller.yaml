detail: ''
exit_code: 0
node: /agent_2/controller
state: DONE
