{# USES_VARIABLES { N } #}
{# Brian2's threshold template for an event whose condition is one boolean variable (rankorder's "spk" and
   "act"): eight unset flags are skipped at once; every other neuron is tested exactly as by Brian2's own. #}
{% extends 'common_group.cpp' %}
{% block maincode %}
    //// MAIN CODE ////////////
    // scalar code
    const int _vectorisation_idx = -1;
    {{scalar_code|autoindent}}

    {% set _eventspace = get_array_name(eventspace_variable) %}
    {% set _flags = get_array_name(variables[owner.events[eventspace_variable.name[1:-5]]]) %}
    long _count = 0;
    size_t _idx = 0;
    while(_idx < N)
    {
        if(_idx + 8 <= N)
        {
            uint64_t _word;
            __builtin_memcpy(&_word, {{_flags}} + _idx, 8);
            if(_word == 0)
            {
                _idx += 8;
                continue;
            }
        }
        const size_t _stop = _idx + 8 < N ? _idx + 8 : N;
        for(; _idx < _stop; _idx++)
        {
            const size_t _vectorisation_idx = _idx;
            {{vector_code|autoindent}}
            if(_cond) {
                {{_eventspace}}[_count++] = _idx;
            }
        }
    }
    {{_eventspace}}[N] = _count;
{% endblock %}

{% block after_code %}
{% set _eventspace = get_array_name(eventspace_variable) %}
{{_eventspace}}[N] = 0;  // Note that this is not an off-by-1-error: the array has N+1 elements
{% endblock %}
